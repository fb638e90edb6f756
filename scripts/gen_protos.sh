#!/usr/bin/env bash
# Regenerate golfer's protobuf modules (src/golfer/io/protos/*_pb2.py and .pyi) from the .proto
# files next to them. Needs grpcio-tools (in the dev extra). The generated files are committed,
# so users never need protoc.
#
#   bash scripts/gen_protos.sh [OUT_ROOT]     (default OUT_ROOT: src; tests write elsewhere)
#
# The runtime-version guard that protoc writes into each module is removed: it would demand a
# protobuf runtime at least as new as this protoc, although the generated code only uses the
# descriptor-pool/builder API that protobuf has had since 3.20 (the io tests pass on 4.21 to 7.x).
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PYTHON:-.venv/bin/python}
out_root=${1:-src}
protos=src/golfer/io/protos
mkdir -p "$out_root"
$py -m grpc_tools.protoc -I src --python_out="$out_root" --pyi_out="$out_root" \
  "$protos/map.proto" "$protos/scenario.proto" "$protos/motion_submission.proto" \
  "$protos/scenario_view.proto" "$protos/example.proto"
$py - "$out_root/golfer/io/protos" <<'PY'
import re
import sys
from pathlib import Path

for path in sorted(Path(sys.argv[1]).glob("*_pb2.py")):
    text = path.read_text()
    text = text.replace("from google.protobuf import runtime_version as _runtime_version\n", "")
    text = re.sub(r"_runtime_version\.ValidateProtobufRuntimeVersion\([^)]*\)\n", "", text)
    if "_runtime_version" in text:
        raise SystemExit(f"{path}: runtime-version guard not removed; update gen_protos.sh")
    path.write_text(text)
PY
echo "gen_protos: wrote $(ls "$out_root"/golfer/io/protos/*_pb2.py | tr '\n' ' ')"
