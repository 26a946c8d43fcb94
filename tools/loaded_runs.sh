#!/bin/bash
# make test on fresh clones of this repository's HEAD, one after another, beside busy
# processes: does the suite stay green on a loaded machine, and how long does it take?
#
#   tools/loaded_runs.sh [RUNS=10] [BUSY=2] [OUT=out/loaded-runs]
#
# Each run clones the repository (as CI does: no .venv, no ../shared, so the real-firmware
# smoke set skips), runs `make test` into OUT/runN.txt and appends one line to
# OUT/index.txt: run, commit, exit code, wall seconds, load average, pytest's summary
# lines. BUSY shell loops (`while :; do :; done`) run beside it and are stopped at the end.
set -u
RUNS=${1:-10}; BUSY=${2:-2}; OUT=$(realpath -m "${3:-out/loaded-runs}")
REPO=$(git -C "$(dirname "$0")/.." rev-parse --show-toplevel)
mkdir -p "$OUT"
pids=()
for _ in $(seq 1 "$BUSY"); do sh -c 'while :; do :; done' & pids+=($!); done
trap 'kill "${pids[@]}" 2>/dev/null' EXIT
for i in $(seq 1 "$RUNS"); do
  work=$(mktemp -d); git clone -q "$REPO" "$work/repo"
  commit=$(git -C "$work/repo" rev-parse --short HEAD); start=$(date +%s)
  (cd "$work/repo" && make test > "$OUT/run$i.txt" 2>&1); rc=$?
  wall=$(( $(date +%s) - start ))
  summary=$(grep -E "(passed|failed|error|skipped).* in [0-9.]+s" "$OUT/run$i.txt" | tr '\n' '|')
  echo "run$i $commit rc=$rc wall=${wall}s load=[$(cut -d' ' -f1-3 /proc/loadavg)] $summary" | tee -a "$OUT/index.txt"
  rm -rf "$work"
done
