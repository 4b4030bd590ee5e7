"""frog_env.libm: the C library's asin/acos/atan2/pow elementwise, whatever numpy dispatches.

The golden trajectories were recorded where numpy calls the C library for these functions
(no AVX-512); on an AVX-512 CPU numpy's own loops differ in the last bit. The subprocess
tests below cap numpy at its AVX2 level (``NPY_DISABLE_CPU_FEATURES``) and check that the
controller's kernels give the bits they give in this process, on any CPU.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import frog_env
from frog_env import libm

CAP = "X86_V4 AVX512_ICL AVX512_SPR"
"""numpy's dispatch targets above AVX2 (names a CPU lacks are ignored)."""

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
arrays = hnp.arrays(np.float64, hnp.array_shapes(max_dims=3, max_side=5), elements=floats)


def _math_or_nan(fn, *args: float) -> float:
    try:
        return fn(*args)
    except (ValueError, OverflowError):
        return math.nan


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and bool(np.all((a == b) | (np.isnan(a) & np.isnan(b))))


@given(arrays)
def test_asin_acos_are_math_elementwise(x: np.ndarray) -> None:
    for fn, ref in ((libm.asin, math.asin), (libm.acos, math.acos)):
        got = fn(x)
        want = np.array([_math_or_nan(ref, v) for v in x.ravel().tolist()]).reshape(x.shape)
        assert got.dtype == np.float64 and _same(got, want)


@given(arrays, arrays)
def test_atan2_broadcasts_like_numpy(y: np.ndarray, x: np.ndarray) -> None:
    try:
        shape = np.broadcast_shapes(y.shape, x.shape)
    except ValueError:
        with pytest.raises(ValueError):
            libm.atan2(y, x)
        return
    got = libm.atan2(y, x)
    yb, xb = np.broadcast_arrays(y, x)
    want = [math.atan2(a, b) for a, b in zip(yb.ravel().tolist(), xb.ravel().tolist(), strict=True)]
    assert _same(got, np.array(want).reshape(shape))


def test_scalars_stay_scalars_and_domain_errors_are_nan() -> None:
    assert libm.asin(0.5) == math.asin(0.5) and type(libm.asin(0.5)) is float
    assert libm.atan2(1.0, -1.0) == math.atan2(1.0, -1.0)
    assert isinstance(libm.asin(np.float64(0.5)), np.floating)
    assert math.isnan(libm.asin(1.5)) and math.isnan(libm.acos(-2.0))
    assert math.isnan(libm.power(-2.0, 0.5)) and libm.power(10.0, 400.0) == math.inf
    assert libm.power(-10.0, 401.0) == -math.inf
    assert _same(libm.power(np.array([[4.0, 0.0]]), 0.5), np.array([[2.0, 0.0]]))


def _in_subprocess(code: str, cap: bool) -> bytes:
    env = dict(os.environ)
    if cap:
        env["NPY_DISABLE_CPU_FEATURES"] = CAP
    else:
        env.pop("NPY_DISABLE_CPU_FEATURES", None)
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, check=True, timeout=120
    )
    return out.stdout


def test_libm_equals_numpy_without_avx512() -> None:
    """Below AVX-512 numpy's arcsin, arccos, arctan2 and power call the C library: the
    reference the golden files were recorded with."""
    code = (
        "import numpy as np, sys\n"
        "from frog_env import libm\n"
        "r = np.random.default_rng(3); u = r.uniform(-1, 1, 20000); v = r.normal(size=20000)\n"
        "a = np.abs(v) * 3\n"
        "pairs = [(np.arcsin(u), libm.asin(u)), (np.arccos(u), libm.acos(u)),\n"
        "         (np.arctan2(u, v), libm.atan2(u, v)), (np.power(a, 1.7), libm.power(a, 1.7))]\n"
        "sys.stdout.write(str([int((x != y).sum()) for x, y in pairs]))\n"
    )
    assert _in_subprocess(code, cap=True) == b"[0, 0, 0, 0]"


def test_controller_kernels_do_not_depend_on_numpy_dispatch() -> None:
    """Joint targets (eq. 5, the knee), the stance angles and the CPG phase of random states,
    hashed with numpy at its best dispatch and capped at AVX2: the same bits."""
    code = (
        "import hashlib, sys, numpy as np\n"
        "from frog_env import cpg, joint_targets as jt\n"
        "from frog_env.amplitude import AmplitudeConfig, Amplitudes\n"
        "r = np.random.default_rng(5); s = r.uniform(-1.2, 1.2, (64, 4, 2))\n"
        "acfg = AmplitudeConfig()\n"
        "u = np.array([0.0, 0.1, 0.0, 0.2])\n"
        "amps = Amplitudes(r.uniform(0.1, 0.3, 4), r.uniform(0.1, 0.3, 4), u)\n"
        "h = hashlib.sha256()\n"
        "for cfg in (jt.JointTargetConfig(), jt.JointTargetConfig(stance_profile='affine'),\n"
        "            jt.JointTargetConfig(lift_exponent=1.5)):\n"
        "    h.update(jt.joint_targets(s, amps, acfg, cfg).tobytes())\n"
        "    h.update(jt.level_knee(s[..., 0] * 0.4, cfg).tobytes())\n"
        "h.update(cpg.phases(s[0]).tobytes())\n"
        "sys.stdout.write(h.hexdigest())\n"
    )
    assert _in_subprocess(code, cap=False) == _in_subprocess(code, cap=True)


def test_the_package_calls_no_dispatch_dependent_numpy_function() -> None:
    """numpy functions whose float64 result depends on its SIMD dispatch (measured in
    docs/design.md, section 8) stay out of frog_env: use frog_env.libm."""
    banned = re.compile(r"\bnp\.(arcsin|arccos|arctan2|arctan|exp|log|power)\(")
    root = Path(frog_env.__file__).parent
    hits = [
        f"{path.relative_to(root)}:{n}: {line.strip()}"
        for path in sorted(root.rglob("*.py"))
        for n, line in enumerate(path.read_text("utf-8").splitlines(), 1)
        if banned.search(line)
    ]
    assert not hits, "\n".join(hits)
