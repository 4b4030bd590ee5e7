"""frog_env.scalar.clamp: numpy's clip of one number, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from frog_env.scalar import clamp

values = st.floats(allow_nan=True, allow_infinity=True, width=64)
bounds = st.floats(allow_nan=False, allow_infinity=True, width=64)
edges = st.sampled_from([0.0, -0.0, 1.0, -1.0, 1e-300, -1e-300])


def _same_bits(a: float, b: float) -> bool:
    return np.float64(a).tobytes() == np.float64(b).tobytes()


@given(values | edges, bounds | edges, bounds | edges)
def test_clamp_is_numpy_clip_bit_for_bit(x: float, lo: float, hi: float) -> None:
    got = clamp(x, lo, hi)
    assert type(got) is float
    assert _same_bits(got, float(np.clip(x, lo, hi)))


def test_clamp_takes_numpy_scalars_and_returns_a_float() -> None:
    got = clamp(np.float64(2.5), 0.0, 1.0)
    assert type(got) is float and got == 1.0
    assert _same_bits(clamp(np.float64(-0.0), -0.0, 0.0), -0.0)
