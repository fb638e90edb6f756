#!/usr/bin/env bash
# Create (or reuse) .venv and install golfer into it.
#   bash scripts/setup.sh                 runtime + demo extras (SUMO, plots, TensorBoard)
#   bash scripts/setup.sh dev             also the test and lint tools, and Chromium for the
#                                         browser tests (apt-get, as root)
#   bash scripts/setup.sh --dry-run [dev] say what would be installed and why; install nothing
#
# PyTorch. pyproject.toml asks for torch>=2.2; where .venv has no torch, torch==2.13.0 is
# installed first, and the build is chosen, not left to the index:
#   - no GPU (`nvidia-smi -L` is missing or lists none): the CPU build, from the PyTorch CPU index
#     ($GOLFER_TORCH_CPU_INDEX, default https://download.pytorch.org/whl/cpu) added to pip's own
#     indexes. Where that index is unreachable, pip's configured indexes and find-links decide: a
#     local wheel directory may hold the CPU build; public PyPI gives the multi-GB CUDA build for
#     Linux x86_64 (the script then says so).
#   - a GPU: torch==2.13.0 from pip's indexes, which on PyPI is the CUDA build.
#   GOLFER_TORCH=cpu or GOLFER_TORCH=cuda overrides the detection.
# At the end the script prints the torch build the environment has.
set -euo pipefail
cd "$(dirname "$0")/.."
torch_version="2.13.0"
cpu_index=${GOLFER_TORCH_CPU_INDEX:-https://download.pytorch.org/whl/cpu}
extras="all"
dry_run=0
for arg in "$@"; do
  case "$arg" in
    dev) extras="dev" ;;
    --dry-run) dry_run=1 ;;
    *) echo "setup: unknown argument $arg (expected: dev, --dry-run)" >&2; exit 2 ;;
  esac
done

gpu_name() {
  # First GPU that nvidia-smi lists, empty when there is none (or no driver).
  command -v nvidia-smi >/dev/null 2>&1 || return 0
  { nvidia-smi -L 2>/dev/null || true; } | sed -n 's/^GPU 0: \(.*\) (UUID.*$/\1/p' | head -n 1
}

reachable() {
  # Can pip's Python reach the index URL $1 (5 s timeout)?
  python3 - "$1" <<'PY' >/dev/null 2>&1
import sys
import urllib.request

urllib.request.urlopen(sys.argv[1].rstrip("/") + "/torch/", timeout=5)
PY
}

torch_build() {
  "$1" -c "import torch; print(torch.__version__, '(CUDA ' + torch.version.cuda + ' build)' if torch.version.cuda else '(CPU build)')"
}

py=.venv/bin/python
if [ "$dry_run" = 0 ] && [ ! -x "$py" ]; then
  python3 -m venv .venv
fi
have_torch=0
if [ -x "$py" ] && "$py" -c "import torch" >/dev/null 2>&1; then
  have_torch=1
fi

torch_args=()
if [ "$have_torch" = 1 ]; then
  echo "setup: keeping the installed torch $(torch_build "$py")"
else
  variant=${GOLFER_TORCH:-}
  gpu=$(gpu_name)
  if [ -z "$variant" ]; then
    if [ -n "$gpu" ]; then variant=cuda; else variant=cpu; fi
    why="nvidia-smi found ${gpu:-no GPU}"
  else
    why="GOLFER_TORCH=$variant"
  fi
  case "$variant" in
    cpu)
      if reachable "$cpu_index"; then
        echo "setup: torch==$torch_version CPU build from $cpu_index ($why)"
        torch_args=(--extra-index-url "$cpu_index")
      else
        echo "setup: torch==$torch_version, CPU build wanted ($why), but $cpu_index is not" \
          "reachable: pip's configured indexes decide (public PyPI gives the CUDA build)"
      fi
      ;;
    cuda) echo "setup: torch==$torch_version from pip's indexes, the CUDA build on PyPI ($why)" ;;
    *) echo "setup: GOLFER_TORCH must be cpu or cuda, not $variant" >&2; exit 2 ;;
  esac
fi
need_chromium=0
if [ "$extras" = "dev" ] && ! command -v chromium >/dev/null 2>&1; then
  need_chromium=1
  echo "setup: chromium for the browser tests (Playwright drives the system browser)"
fi
echo "setup: golfer[$extras] in editable mode into .venv"
if [ "$dry_run" = 1 ]; then
  echo "setup: --dry-run: nothing installed"
  exit 0
fi

$py -m pip install --quiet --upgrade pip >/dev/null 2>&1 || true
if [ "$have_torch" = 0 ]; then
  $py -m pip install --quiet "torch==$torch_version" ${torch_args[@]+"${torch_args[@]}"}
  build=$(torch_build "$py")
  echo "setup: installed torch $build"
  if [ "$variant" = cpu ] && [[ "$build" == *CUDA* ]]; then
    echo "setup: warning: this is the CUDA build though no GPU is used; for the smaller CPU" \
      "build make $cpu_index reachable (or set GOLFER_TORCH_CPU_INDEX) and rerun in a new .venv" >&2
  fi
fi
if [ "$need_chromium" = 1 ]; then
  if command -v apt-get >/dev/null 2>&1 && [ "$(id -u)" = "0" ]; then
    echo "setup: installing chromium (apt-get)"
    apt-get update -qq >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
  else
    echo "setup: no chromium and no root apt-get: the browser tests will skip" >&2
  fi
fi
$py -m pip install --quiet -e ".[$extras]"
$py -c "import golfer"
