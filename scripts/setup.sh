#!/usr/bin/env bash
# Create (or reuse) .venv and install golfer into it.
#   bash scripts/setup.sh          runtime + demo extras (SUMO, plots, TensorBoard)
#   bash scripts/setup.sh dev      also the test and lint tools, and Chromium for the browser tests
# torch==2.13.0 is installed first where no torch is present, so that the `torch>=2.2` range of
# pyproject.toml is met without pulling a multi-GB CUDA build.
set -euo pipefail
cd "$(dirname "$0")/.."
extras="all"
[ "${1:-}" = "dev" ] && extras="dev"
if [ ! -x .venv/bin/python ]; then
  python3 -m venv .venv
fi
py=.venv/bin/python
$py -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
if ! $py -c "import torch" >/dev/null 2>&1; then
  echo "setup: installing torch==2.13.0"
  $py -m pip install --quiet "torch==2.13.0"
fi
if [ "$extras" = "dev" ] && ! command -v chromium >/dev/null 2>&1; then
  # The browser tests drive the system Chromium with Playwright (no browser download).
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = "0" ]; then
    echo "setup: installing chromium (apt-get)"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "setup: no chromium and no root apt-get: the browser tests will skip" >&2
  fi
fi
echo "setup: installing golfer[$extras]"
$py -m pip install --quiet -e ".[$extras]"
$py -c "import golfer" 
