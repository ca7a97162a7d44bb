#!/usr/bin/env bash
# README command 1: build everything and run the main job on the bundled defaults.
# Needs only the Rust toolchain pinned in rust-toolchain.toml (rustup installs it on first use).
set -euo pipefail
cd "$(dirname "$0")/.."
command -v cargo >/dev/null || { echo "cargo not found: install Rust from https://rustup.rs" >&2; exit 1; }
cargo build --release --locked
bin=target/release/cooptraj

echo "== synthetic data set: 20 scenes, seed 0, in demo/ =="
"$bin" synth --out demo --scenes 20 --seed 0
"$bin" summary demo/forecasting --maps demo/map_files

echo "== bundled real Argoverse 1 scenes (tests/fixtures) =="
"$bin" summary tests/fixtures/argoverse1/forecasting --maps tests/fixtures/argoverse1/map_files

echo "== graphs of the bundled real scenes (training-mode draws, seed 0) -> demo/graphs/*.npz =="
"$bin" graph tests/fixtures/argoverse1/forecasting --maps tests/fixtures/argoverse1/map_files \
    --mode train --seed 0 --out demo/graphs
"$bin" graph tests/fixtures/argoverse1/forecasting --maps tests/fixtures/argoverse1/map_files \
    --mode train --time
