"""numpy's clip of one number, without numpy's per-call cost.

``np.clip`` on a Python float costs several microseconds (argument dispatch, a 0-d array
and back); the controller's stages call it a few times per robot and control step. The
function here gives the same result, bit for bit, for every ``x`` (NaN passes through,
signed zeros are kept) and finite bounds (``tests/test_scalar.py``).
"""

from __future__ import annotations


def clamp(x: float, lo: float, hi: float) -> float:
    """``float(np.clip(x, lo, hi))`` for finite ``lo`` and ``hi``: ``max(x, lo)``, then
    ``min(., hi)`` (so ``lo > hi`` gives ``hi``, as numpy does)."""
    t = lo if x < lo else x
    return float(hi if t > hi else t)
