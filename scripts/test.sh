#!/usr/bin/env bash
# Run the test suite: set up (or reuse) .venv with frog-env[dev,train,plot,cluster,zoo], then
# pytest in parallel (pytest-xdist). Extra arguments go to pytest, e.g. `scripts/test.sh -k env -x`.
set -euo pipefail
# shellcheck source=scripts/setup.sh
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
# setup.sh leaves us in the repo root with .venv/bin on PATH and MUJOCO_GL=egl exported.
exec .venv/bin/python -m pytest -q -n auto "$@"
