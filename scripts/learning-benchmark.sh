#!/usr/bin/env bash
# TD3 and SAC on one task for seeds 0-2, two runs at a time (one per core); each run's cell
# folder (curve, diagnostics, policy), logs and a summary in reports/learning-benchmark/.
# Usage: scripts/learning-benchmark.sh [steps=100000] [task=hopper]
set -euo pipefail
cd "$(dirname "$0")/.."
steps=${1:-100000}
task=${2:-hopper}
out=reports/learning-benchmark
cargo build --release --quiet
# A private copy of the binary, so that rebuilding while this runs changes nothing.
bin=$(mktemp)
trap 'rm -f "$bin"' EXIT
cp target/release/c2hrl "$bin"
mkdir -p "$out"

run() {
  "$bin" train --task "$task" --method "$1" --seed "$2" --total-steps "$steps" \
    --out "$out/$task-$1-seed$2" > "$out/$task-$1-seed$2.log" 2>&1
}
failed=0
start=$(date +%s)
for method in td3 sac; do
  for seed in 0 1 2; do
    run "$method" "$seed" &
    if [ "$(jobs -rp | wc -l)" -ge 2 ]; then wait -n || failed=1; fi
  done
done
while [ "$(jobs -rp | wc -l)" -gt 0 ]; do wait -n || failed=1; done
{
  echo "# $task, $steps steps, seeds 0-2; commit $(git rev-parse --short HEAD); $(date -u +%F); wall $(( $(date +%s) - start )) s"
  for method in td3 sac; do "$bin" curves summary "$out/$task-$method"-seed?; done
} | tee "$out/$task-summary.txt"
[ "$failed" -eq 0 ] || { echo "some runs failed: see $out/*.log" >&2; exit 1; }
