#!/usr/bin/env bash
# Sweep benchmark: the README's 40-point running-safety chart (examples/seed/alverca_2car_chart.toml:
# 2-car train, 10-span Alverca viaduct, alert-limit track, 8 speeds x 5 earthquake intensities) with
# --jobs 2, then its 8-point column at a_g = 1.05 m/s² (all 8 speeds) with --jobs 1, with --jobs 2 and
# through the dask runner (LocalCluster, 2 workers), for points per minute and the dask overhead per
# point. Prints one line per run; leaves the outputs in OUT (default: a new temporary directory).
#   bash scripts/bench_sweep.sh [OUT]
# Needs the venv of scripts/test.sh (.venv with dask) for the dask line; skipped without it.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-$(mktemp -d)}
mkdir -p "$out"
cargo build --release --quiet
cargo run --release --quiet -p fmu-build >/dev/null
bin=$PWD/target/release/railbridge
full=examples/seed/alverca_2car_chart.toml
column=$out/column.toml
# The same sweep with the intensity axis cut to one value: 8 points, one per speed.
sed 's/^earthquake\.ag = .*/earthquake.ag = [1.05]/' "$full" >"$column"
grep -q '^earthquake.ag = \[1.05\]' "$column" || { echo "bench_sweep: could not cut the axis of $full" >&2; exit 1; }

timed() {
  local label=$1 points=$2; shift 2
  local t0 t1
  t0=$(date +%s.%N)
  "$@" >"$out/$label.log" 2>&1 || { echo "$label failed: see $out/$label.log" >&2; exit 1; }
  t1=$(date +%s.%N)
  local wall
  wall=$(echo "$t1 - $t0" | bc)
  printf '%-16s %3d points  %8.1f s wall  %6.2f points/min\n' "$label" "$points" "$wall" \
    "$(echo "60 * $points / $wall" | bc -l)"
  echo "$wall" >"$out/$label.wall"
}

echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
timed chart40_jobs2 40 "$bin" sweep "$full" --out "$out/chart40" --jobs 2
"$bin" chart "$out/chart40" >/dev/null
timed column8_jobs1 8 "$bin" sweep "$column" --out "$out/column_j1" --jobs 1
timed column8_jobs2 8 "$bin" sweep "$column" --out "$out/column_j2" --jobs 2
if [[ -x .venv/bin/python ]] && .venv/bin/python -c 'import dask.distributed' 2>/dev/null; then
  timed column8_dask 8 env PYTHONPATH=python RAILBRIDGE="$bin" .venv/bin/python -m railbridge_dask "$column" \
    --out "$out/column_dask" --workers 2
  cmp <(cut -d, -f1-5 "$out/column_j2/points.csv") <(cut -d, -f1-5 "$out/column_dask/points.csv") \
    || echo "warning: the dask table's leading columns differ from the local one" >&2
  printf 'dask overhead per point (2 workers vs --jobs 2, same 8 points): %.2f s\n' \
    "$(echo "($(cat "$out/column8_dask.wall") - $(cat "$out/column8_jobs2.wall")) / 8" | bc -l)"
else
  echo "column8_dask     skipped: no .venv with dask (run bash scripts/test.sh once)"
fi
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "outputs: $out (chart: $out/chart40/chart.png)"
