"""Train TD3 (Stable-Baselines3, CPU) on a frog_env id: ``python -m train.td3``.

    python -m train.td3 --env frog_env/FrogCrossFoothold-v0 --seed 0 --out runs/td3_s0

The off-policy pipeline of :mod:`train.offpolicy` with TD3's arguments
(:class:`train.offpolicy_config.TD3Args`); ``--help`` lists them with their defaults.
"""

from __future__ import annotations

from pathlib import Path

from train import offpolicy


def main(argv: list[str] | None = None) -> Path:
    """Train TD3; returns the run folder."""
    return offpolicy.main("td3", argv)


if __name__ == "__main__":
    main()
