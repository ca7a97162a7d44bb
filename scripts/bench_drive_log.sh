#!/usr/bin/env bash
# Long synthetic drives through `cooptraj mcap` (BENCHMARKS.md, "Drive logs (MCAP)"): for each
# scene count N, `cooptraj synth --scenes N` (scenes of 50 steps, 4.9 s), `mcap convert` (the
# scenes one after another, 10 s between a scene's last step and the next one's first: a log of
# N x 4.9 + (N - 1) x 10 s), then `mcap predict` with the bundled weights, each under
# /usr/bin/time -v. Prints one row per N: log time, messages, steps predicted and not, log sizes,
# predict's wall time, CPU time (user + system), steps/s and peak RSS, and convert's wall time
# and peak RSS. An argument NxK drives the same N scenes K times over (N x K scenes, the largest
# scene the same as N's: what differs from N's row is the log's length alone).
#
# Usage: scripts/bench_drive_log.sh [N | NxK ...]      (default: 60 360 60x6; release build)
#        WORK=DIR keeps the files in DIR (default: a temporary folder, removed at the end).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/cooptraj
cargo build --release --locked --bin cooptraj >&2
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(60 360 60x6)
if [ -n "${WORK:-}" ]; then
    work=$WORK
    mkdir -p "$work"
else
    work=$(mktemp -d)
    trap 'rm -rf "$work"' EXIT
fi

# field FILE LABEL: the value after "LABEL: " in /usr/bin/time -v's report.
field() { sed -n "s/^[[:space:]]*$2: //p" "$1"; }
# seconds FILE: the wall-clock time in seconds.
seconds() {
    field "$1" 'Elapsed (wall clock) time (h:mm:ss or m:ss)' |
        awk -F: '{ s = 0; for (i = 1; i <= NF; i++) s = s * 60 + $i; print s }'
}
rss_mib() { awk '{ printf "%.1f", $1 / 1024 }' <<<"$(field "$1" 'Maximum resident set size (kbytes)')"; }
mb() { awk '{ printf "%.1f", $1 / 1e6 }' <<<"$(stat -c %s "$1")"; }

cpu() { awk '/User time|System time/ { s += $NF } END { printf "%.1f", s }' "$1"; }

echo "| scenes | log time | messages | steps predicted | not predicted | log in / out | predict wall | predict CPU | steps/s | predict peak RSS | convert wall | convert peak RSS |"
echo "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
for arg in "${counts[@]}"; do
    base=${arg%x*}
    repeat=1
    [ "$arg" = "$base" ] || repeat=${arg#*x}
    n=$((base * repeat))
    d=$work/s$arg
    "$bin" synth --out "$d/synth" --scenes "$base" --seed 0 >/dev/null
    mkdir -p "$d/forecasting"
    ln -sfn synth/map_files "$d/map_files"
    for ((r = 0; r < repeat; r++)); do
        for f in "$d"/synth/forecasting/*.csv; do
            ln -sf "$f" "$d/forecasting/r${r}_$(basename "$f")"
        done
    done
    /usr/bin/time -v -o "$d/convert.time" "$bin" mcap convert "$d/forecasting" \
        --maps "$d/map_files" --theta-gt 1 --theta-type 0.5 -o "$d/drive.mcap" >"$d/convert.out"
    if ! /usr/bin/time -v -o "$d/predict.time" "$bin" mcap predict "$d/drive.mcap" \
        --maps "$d/map_files" -o "$d/predicted.mcap" >"$d/predict.out" 2>"$d/predict.err"; then
        grep -v '^predict \[' "$d/predict.err" >&2
        exit 1
    fi
    wall=$(seconds "$d/predict.time")
    steps=$(sed -n 's/.*: \([0-9]*\) steps predicted from \([0-9]*\) messages/\1/p' "$d/predict.out")
    messages=$(sed -n 's/.*steps predicted from \([0-9]*\) messages/\1/p' "$d/predict.out")
    skipped=$(sed -n 's/^not predicted: \([0-9]*\) steps.*/\1/p' "$d/predict.out")
    hours=$(awk -v n="$n" 'BEGIN { s = n * 4.9 + (n - 1) * 10; printf "%.2f h (%d s)", s / 3600, s }')
    rate=$(awk -v s="$steps" -v w="$wall" 'BEGIN { printf "%.1f", s / w }')
    label=$n
    [ "$repeat" = 1 ] || label="$n ($base x $repeat)"
    echo "| $label | $hours | $messages | $steps | $skipped | $(mb "$d/drive.mcap") / $(mb "$d/predicted.mcap") MB | ${wall} s | $(cpu "$d/predict.time") s | $rate | $(rss_mib "$d/predict.time") MiB | $(seconds "$d/convert.time") s | $(rss_mib "$d/convert.time") MiB |"
    sed 's/^/    /' "$d/predict.out" >&2
done
