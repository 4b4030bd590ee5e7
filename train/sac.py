"""Train SAC (Stable-Baselines3, CPU) on a frog_env id: ``python -m train.sac``.

    python -m train.sac --env frog_env/FrogCrossFoothold-v0 --seed 0 --out runs/sac_s0

The off-policy pipeline of :mod:`train.offpolicy` with SAC's arguments
(:class:`train.offpolicy_config.SACArgs`); ``--help`` lists them with their defaults.
"""

from __future__ import annotations

from pathlib import Path

from train import offpolicy


def main(argv: list[str] | None = None) -> Path:
    """Train SAC; returns the run folder."""
    return offpolicy.main("sac", argv)


if __name__ == "__main__":
    main()
