"""Training scripts (run from the repo root as ``python -m train.ppo``; not installed)."""
