#!/usr/bin/env bash
# Set up .venv (runtime + SUMO + plots), then run the whole pipeline on simulated data:
# simulate -> preprocess -> train -> predict -> evaluate (vs constant velocity) -> viz -> submit.
# Arguments go to `golfer demo` (e.g. `bash scripts/demo.sh --quick`); the default output is demo_out/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if [[ " $* " != *" --out "* ]]; then
  set -- --out demo_out "$@"
fi
exec .venv/bin/golfer demo "$@"
