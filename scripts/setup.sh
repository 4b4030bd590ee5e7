#!/usr/bin/env bash
# Create or reuse .venv in the repo root and install frog-env with the extras it needs.
# Sourced by scripts/evaluate.sh and scripts/test.sh; safe to run again (it is idempotent
# and fast once the venv is up to date).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
EXTRAS="${FROG_EXTRAS:-dev,train,plot,cluster,zoo}"
PY="${PYTHON:-python3}"

# Headless rendering (MUJOCO_GL=egl) needs Mesa's EGL; install it from Debian if missing.
need_pkgs=()
for p in libegl1 libegl-mesa0 libgl1-mesa-dri libglx-mesa0; do
  dpkg -s "$p" >/dev/null 2>&1 || need_pkgs+=("$p")
done
if [ "${#need_pkgs[@]}" -gt 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "[setup] installing system packages: ${need_pkgs[*]}"
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_pkgs[@]}" >/dev/null
fi

if [ ! -x .venv/bin/python ]; then
  echo "[setup] creating .venv"
  "$PY" -m venv .venv
fi
stamp=".venv/.frog-env-installed"
hash=$(cat pyproject.toml constraints.txt | sha256sum | cut -c1-16)-"$EXTRAS"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$hash" ]; then
  echo "[setup] installing frog-env[$EXTRAS] into .venv"
  .venv/bin/python -m pip install -q --upgrade pip
  .venv/bin/python -m pip install -q -c constraints.txt -e ".[$EXTRAS]"
  echo "$hash" > "$stamp"
fi
export MUJOCO_GL="${MUJOCO_GL:-egl}"
export PATH="$ROOT/.venv/bin:$PATH"
