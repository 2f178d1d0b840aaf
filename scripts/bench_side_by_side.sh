#!/usr/bin/env bash
# Old and new code side by side in one run: the Alverca crossing at 300 km/h on 4.5 mm irregularities,
# co-simulated with each coupling algorithm and solved monolithically, each with the old build and then
# the new one, back to back.
#   bash scripts/bench_side_by_side.sh OLD_CHECKOUT [TRAIN] [STOP_S] [ALGORITHMS]
# OLD_CHECKOUT: a built checkout of the old commit (e.g. `git worktree add ../old c34d3d2`, then
# `cargo build --release && cargo run --release -p fmu-build` in it). TRAIN: a name in resources/trains
# (default shinkansen_4car) or a train file. ALGORITHMS: space-separated (default "iqn-ils iqn-imvj
# aitken relaxation gauss-seidel"; relaxation runs with ω = 0.5, the best constant factor).
# PAIRS=N (environment): then N more pairs of the default IQN-ILS run, old and new alternated, with
# their factors and the median (the machine's speed drifts between runs; pairs are what to quote).
set -euo pipefail
cd "$(dirname "$0")/.."
old=$(cd "$1" && pwd)
train=${2:-shinkansen_4car}
stop=${3:-2.0}
algorithms=${4:-iqn-ils iqn-imvj aitken relaxation gauss-seidel}
new=$(pwd)
out=$(mktemp -d)
common=(--set train.file="$train" --set speed=83.3333333333 --set x_start=-25
        --set irregularity.peak=0.0045 --set bridge.file=alverca --stop "$stop"
        --continue-on-divergence --record train.max.nadal --out "$out/r.csv")
echo "$train on alverca, 300 km/h, 4.5 mm irregularities, $stop s simulated; old = $old"
run() {
  local label=$1 dir=$2 kind=$3 t0 t1 log
  shift 3
  t0=$(date +%s.%N)
  if [[ $kind == monolithic ]]; then
    log=$("$dir/target/release/railbridge" monolithic "${common[@]}" "$@" 2>&1 | grep -E '^(steps|wall)' || true)
  else
    local extra=()
    [[ $kind == relaxation ]] && extra=(--omega 0.5 --max-iterations 200)
    log=$("$dir/target/release/railbridge" cosim --train "$dir/dist/train.fmu" --bridge "$dir/dist/bridge.fmu" --algorithm "$kind" "${extra[@]}" "${common[@]}" "$@" 2>&1 | grep -E '^(steps|wall)' || true)
  fi
  t1=$(date +%s.%N)
  printf '%-30s %8.2f s wall  %s\n' "$label" "$(echo "$t1 - $t0" | bc)" "$(echo "$log" | tr '\n' ' ')"
}
for kind in monolithic $algorithms; do
  run "old $kind" "$old" "$kind"
  run "new $kind" "$new" "$kind"
done
# The new code's defaults are the train's cars on one thread per core and the units called one after
# the other; also the new code on one thread (as the old code), and with the overlapped first
# evaluation of each step (the bridge's costly part beside the train's first iteration).
run "new iqn-ils, threads 1" "$new" iqn-ils --threads 1
run "new iqn-ils, overlap on" "$new" iqn-ils --overlap on
run "new iqn-ils, threads 1, overlap on" "$new" iqn-ils --threads 1 --overlap on
run "new monolithic, threads 1" "$new" monolithic --threads 1
pairs=${PAIRS:-0}
if (( pairs > 0 )); then
  factors=()
  for ((i = 1; i <= pairs; i++)); do
    times=()
    for dir in "$old" "$new"; do
      t0=$(date +%s.%N)
      "$dir/target/release/railbridge" cosim --train "$dir/dist/train.fmu" --bridge "$dir/dist/bridge.fmu" "${common[@]}" >/dev/null 2>&1 || true
      t1=$(date +%s.%N)
      times+=("$(echo "$t1 - $t0" | bc)")
    done
    f=$(echo "scale=4; ${times[0]} / ${times[1]}" | bc)
    factors+=("$f")
    printf 'pair %2d: old %6.2f s, new %5.2f s, factor %.2f\n' "$i" "${times[0]}" "${times[1]}" "$f"
  done
  printf '%s\n' "${factors[@]}" | sort -n | awk '{v[NR] = $1} END {m = (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2; printf "median factor of %d pairs: %.2f (%.2f to %.2f)\n", NR, m, v[1], v[NR]}'
fi
rm -rf "$out"
