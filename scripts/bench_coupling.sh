#!/usr/bin/env bash
# Coupling benchmark: a Shinkansen-type train crosses the Alverca viaduct (10 spans with their
# ballasted track) at 300 km/h on synthetic irregularities, co-simulated with every algorithm and solved
# monolithically. Prints wall time per simulated second, iterations per step and the time split.
#   bash scripts/bench_coupling.sh [TRAIN] [PEAK_M] [STOP_S]
# (defaults: shinkansen_2car, 0.0045 m, 3.55 s = the full crossing of the 2-car train; the train is a
# name in resources/trains, e.g. shinkansen_4car, or a path to a train file)
set -euo pipefail
cd "$(dirname "$0")/.."
train=${1:-shinkansen_2car}
peak=${2:-0.0045}
stop=${3:-3.55}
cargo build --release --quiet
cargo run --release --quiet -p fmu-build >/dev/null
out=$(mktemp -d)
common=(--set train.file="$train" --set speed=83.3333333333 --set x_start=-25
        --set irregularity.peak="$peak" --set bridge.file=alverca --stop "$stop"
        --continue-on-divergence --record train.max.nadal --out "$out/r.csv")
echo "$train on alverca, 300 km/h, irregularity peak $peak m, $stop s simulated"
run() {
  local label=$1; shift
  local t0 t1 log
  t0=$(date +%s.%N)
  log=$("$@" 2>&1 | grep -E '^(steps|wall)' || true)
  t1=$(date +%s.%N)
  printf '%-28s %8.2f s wall  %s\n' "$label" "$(echo "$t1 - $t0" | bc)" "$(echo "$log" | tr '\n' ' ')"
}
run "monolithic" ./target/release/railbridge monolithic "${common[@]}"
for alg in newton iqn-ils iqn-imvj aitken gauss-seidel; do
  run "cosim $alg" ./target/release/railbridge cosim --train dist/train.fmu --bridge dist/bridge.fmu --algorithm "$alg" "${common[@]}"
done
for w in 0.3 0.5 0.7; do
  run "cosim relaxation $w" ./target/release/railbridge cosim --train dist/train.fmu --bridge dist/bridge.fmu --algorithm relaxation --omega "$w" --max-iterations 200 "${common[@]}"
done
rm -rf "$out"
