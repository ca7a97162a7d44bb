#!/usr/bin/env bash
# README command 2: the whole test suite (formatting, lints, every Rust and Python test). CI runs
# this on a clean clone. Needs the Rust toolchain (rust-toolchain.toml) and Python >= 3.11 with
# venv (tested on 3.11); the Python dependencies go into .venv (crates/py/requirements-dev.txt).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo >/dev/null || { echo "cargo not found: install Rust from https://rustup.rs" >&2; exit 1; }
PY=${PYTHON:-python3}
command -v "$PY" >/dev/null || { echo "$PY not found: install Python >= 3.11" >&2; exit 1; }
"$PY" -c 'import sys; sys.exit(sys.version_info < (3, 11))' || {
    echo "$PY is Python $("$PY" -c 'import platform; print(platform.python_version())'): cooptraj needs >= 3.11 (tested on 3.11); set PYTHON" >&2
    exit 1
}

# CI machines have had little disk: say how much there is, build without incremental caches (a
# clean clone never reuses them) and keep no pip cache (torch's CUDA wheels are about 4 GB).
echo "== disk: $(df -h . | awk 'NR == 2 {print $4 " free of " $2}') =="
export CARGO_INCREMENTAL=0 PIP_NO_CACHE_DIR=1

echo "== Rust: fmt, clippy, tests =="
cargo fmt --all -- --check
cargo clippy --workspace --all-targets --locked -- -D warnings
cargo test --workspace --locked

echo "== Python: .venv, pip install ./crates/py, ruff, pytest =="
[ -x .venv/bin/python ] || "$PY" -m venv .venv
.venv/bin/python -m pip install -q -r crates/py/requirements-dev.txt
.venv/bin/python -m pip install -q ./crates/py
.venv/bin/ruff format --check crates/py tools benches
.venv/bin/ruff check crates/py tools benches
cargo build --locked -q --bin cooptraj
COOPTRAJ_CLI=target/debug/cooptraj .venv/bin/python -m pytest -q crates/py/tests
