#!/usr/bin/env bash
# Set up .venv (runtime + SUMO + plots), then run the whole pipeline on simulated data:
# simulate -> preprocess -> train -> predict -> evaluate (vs constant velocity) -> viz -> submit.
# Arguments go to `golfer demo` (e.g. `bash scripts/demo.sh --quick`); results land in golfer-demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/golfer demo "$@"
