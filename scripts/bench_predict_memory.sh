#!/usr/bin/env bash
# BENCHMARKS.md "cooptraj predict on a folder": peak memory must not grow with the number of
# scenes. Predicts 200 and 2,000 synthetic scenes (seed 1001, theta_gt 1, theta_type 0.5) with the
# bundled weights on 2 threads and prints wall time and peak resident set (GNU time) of each.
# Needs a release build (cargo build --release) and /usr/bin/time.
set -euo pipefail
cd "$(dirname "$0")/.."
BIN=${BIN:-target/release/cooptraj}
WORK=$(mktemp -d)
trap 'rm -rf "$WORK"' EXIT
"$BIN" synth --out "$WORK/synth" --scenes 2000 --seed 1001 >/dev/null
mkdir -p "$WORK/s200"
ls "$WORK/synth/forecasting" | sort | head -200 | while read -r f; do
    ln -s "$WORK/synth/forecasting/$f" "$WORK/s200/$f"
done
for name in s200 synth/forecasting; do
    scenes=$(ls "$WORK/$name" | wc -l)
    /usr/bin/time -f "predict_dir scenes=$scenes wall_s=%e peak_rss_mib=%M" \
        "$BIN" predict "$WORK/$name" --maps "$WORK/synth/map_files" --theta-gt 1 \
        --theta-type 0.5 --threads 2 --out "$WORK/out-$scenes" >/dev/null 2>"$WORK/err-$scenes" ||
        { cat "$WORK/err-$scenes" >&2; exit 1; }
    tail -1 "$WORK/err-$scenes" | awk '{ $NF = sprintf("peak_rss_mib=%.0f", substr($NF, 14) / 1024); print }'
done
