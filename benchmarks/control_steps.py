"""A look at every control step of one env, for the diagnostic scripts.

The env steps its physics through ``FrogSim.step_tuple``, once per 20 ms control step; the
scripts that need what happens inside an env step (actuator forces, foot heights, the
commands themselves) wrap that method on the one sim they rerun, and on nothing else.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from baselines.policies import Policy, load_policy
from baselines.results_io import check_writable, load_results
from frog_env.sim import FrogSim


@contextmanager
def each_control_step(sim: FrogSim, fn: Callable[[Any, Any], None]) -> Iterator[None]:
    """Inside the block, ``fn(ctrl, result)`` runs after every ``sim.step_tuple(ctrl)`` of
    this sim instance (``result``: the step's tuple, returned unchanged); the method is
    the class's again afterwards."""
    step = sim.step_tuple

    def watched(ctrl: Any) -> Any:
        result = step(ctrl)
        fn(ctrl, result)
        return result

    sim.step_tuple = watched  # type: ignore[method-assign]  # this instance only
    try:
        yield
    finally:
        del sim.step_tuple


def rerun_inputs(
    parser: argparse.ArgumentParser, args: argparse.Namespace, spec: str | None = None
) -> tuple[dict[str, Any], Policy]:
    """(``args.results`` read, the policy that reruns it): ``spec``, or else the file's own
    policy spec; ``parser.error`` on a bad file, spec or unwritable ``args.json``."""
    try:
        if args.json is not None:
            check_writable(args.json, "--json")
        results = load_results(args.results)
        if spec is None:
            own = results.get("policy")
            spec = own.get("spec") if isinstance(own, dict) else None
        if not isinstance(spec, str):
            raise ValueError(f"{args.results}: its policy has no spec to rebuild it from")
        return results, load_policy(spec)
    except ValueError as err:
        parser.error(str(err))
