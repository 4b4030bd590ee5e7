"""Evaluation machinery of frog-env: fixed seeded suites, policies, metrics, plots.

A repo-level folder (not installed with the package), run from the repo root::

    python -m baselines.evaluate --policy scripted --suite flat sparse --episodes 5
    python -m baselines.plot results.json --episode 0 --out plots/

Modules, in data-flow order: :mod:`baselines.suites` (which layouts, which env settings),
:mod:`baselines.policies` (what acts), :mod:`baselines.evaluate` (runs episodes),
:mod:`baselines.metrics` (per-episode figures and per-suite summaries), :mod:`baselines.plot`
(the paper's figures for one crossing, and a video).
"""
