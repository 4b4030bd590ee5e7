#!/usr/bin/env bash
# The main job: set up (or reuse) .venv, then evaluate the scripted baseline (the paper's
# controller) on the default suites. Extra arguments go to baselines.evaluate, e.g.
# `scripts/evaluate.sh --suite dense --episodes 50`.
set -euo pipefail
# shellcheck source=scripts/setup.sh
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
mkdir -p results
if [ "$#" -eq 0 ]; then
  set -- --suite flat sparse --episodes 5 --seed 0
fi
exec .venv/bin/python -m baselines.evaluate --policy scripted --out results/scripted.json "$@"
