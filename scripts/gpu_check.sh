#!/usr/bin/env bash
# The CUDA checks (fast/plain parity, paper training throughput and peak GPU memory, the trainer
# and the evaluation on the GPU) for a machine with one NVIDIA GPU that may have no network and
# no Rust toolchain: only Python (3.11 or later) with a CUDA build of torch >= 2.11 installed.
#
#   bash scripts/gpu_check.sh --build-wheel [--wheel-dir DIR]
#       beforehand, on any machine with the Rust toolchain: writes the project's abi3 wheel
#       (Python >= 3.11) into DIR (default dist/gpu-check; ignored by git, so name it in the
#       device tool's carry, or copy it beside the checkout)
#   bash scripts/gpu_check.sh [--dry-run] [--wheel-dir DIR]
#       on the GPU machine: installs that wheel with pip --no-index --no-deps into a folder of
#       its own (the machine's torch, numpy and PyG stay as they are), then runs
#       scripts/gpu_check.py, at most 8 minutes on an H100; --dry-run: the same on the CPU at a
#       few steps (CI runs it)
#
# PYTHON picks the interpreter (default python3). Standard output ends with one `gpu_check ...`
# line per figure; BENCHMARKS.md ("GPU check") says how to read them.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
WHEELS=dist/gpu-check
BUILD=0
DRY=()
while [ $# -gt 0 ]; do
    case "$1" in
        --build-wheel) BUILD=1 ;;
        --dry-run) DRY=(--dry-run) ;;
        --wheel-dir) WHEELS=${2:?--wheel-dir needs a folder}; shift ;;
        -h|--help) sed -n '2,19p' "$0"; exit 0 ;;
        *) echo "gpu_check.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
    shift
done

if [ "$BUILD" = 1 ]; then
    command -v cargo >/dev/null || { echo "gpu_check.sh --build-wheel needs cargo (rust-toolchain.toml)" >&2; exit 1; }
    mkdir -p "$WHEELS"
    rm -f "$WHEELS"/cooptraj-*.whl
    "$PY" -m pip wheel -q --no-deps --wheel-dir "$WHEELS" ./crates/py
    wheel=$(ls "$WHEELS"/cooptraj-*.whl)
    # The newest glibc symbol version the extension needs: the GPU machine's glibc must be at
    # least this (ldd --version there).
    glibc=$("$PY" - "$wheel" <<'EOF'
import re, sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z:
    data = b"".join(z.read(n) for n in z.namelist() if n.endswith(".so"))
found = {tuple(int(x) for x in v.split(b".")) for v in re.findall(rb"GLIBC_(\d+\.\d+(?:\.\d+)?)", data)}
print(".".join(map(str, max(found))) if found else "none")
EOF
)
    echo "gpu_check.sh: wrote $wheel (needs glibc >= $glibc)"
    exit 0
fi

shopt -s nullglob
wheels=("$WHEELS"/cooptraj-*.whl)
if [ ${#wheels[@]} -ne 1 ]; then
    echo "gpu_check.sh: expected one cooptraj wheel in $WHEELS, found ${#wheels[@]}; run 'bash scripts/gpu_check.sh --build-wheel' on a machine with Rust first" >&2
    exit 1
fi
"$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' || { echo "gpu_check.sh: $PY is older than Python 3.11" >&2; exit 1; }
"$PY" -c 'import torch, numpy' 2>/dev/null || {
    echo "gpu_check.sh: $PY cannot import torch and numpy; the check expects a CUDA build of torch >= 2.11 installed" >&2
    exit 1
}
SITE=$(mktemp -d "${TMPDIR:-/tmp}/cooptraj-gpu-check.XXXXXX")
trap 'rm -rf "$SITE"' EXIT
"$PY" -m pip install -q --no-index --no-deps --target "$SITE" "${wheels[0]}"
glibc=$( (ldd --version 2>/dev/null || true) | head -n 1)
echo "gpu_check.sh: ${glibc:-glibc unknown}; wheel ${wheels[0]##*/}" >&2
PYTHONPATH="$SITE${PYTHONPATH:+:$PYTHONPATH}" "$PY" scripts/gpu_check.py "${DRY[@]}"
