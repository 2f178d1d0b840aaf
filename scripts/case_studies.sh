#!/bin/bash
# Regenerates the case studies of docs/case-studies.md. Alverca: the sweeps of Tables 2 and 3 (the
# seed's single record and the 3-record envelope), the time histories of Figs. 4 and 5, the
# running-safety charts of Fig. 6 and the tables side by side with the paper's. Volga (`volga`): the
# extreme run of Figs. 8 and 9 and the chart sweep of Fig. 10. `sensitivity`: the assumed properties
# varied one at a time at points of both studies (scripts/sensitivity.py).
#
#   bash scripts/case_studies.sh [all|sweeps|figures|tables|volga|volga_yaw2|sensitivity]   (default: all)
#
# Environment: RB (the railbridge binary, default target/release/railbridge), RUNS (the sweeps'
# output folder, default runs), JOBS (points at once, default 1), DOC (where the figures and tables
# go, default docs/case-studies). Run from the repository root after
#   cargo run --release -p fmu-build && cargo build --release --bin railbridge
# Sweeps resume: a re-run skips the points already in DIR/points.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
RB=${RB:-target/release/railbridge}
RUNS=${RUNS:-runs}
JOBS=${JOBS:-1}
DOC=${DOC:-docs/case-studies}
SEED=examples/seed

log() { echo "$(date +%T) $*" >&2; }

# seed_records SINGLE_DIR TARGET_DIR R: a sweep with R records per point whose record 0 is the
# single-record sweep's point (same seed: the same scenario, bit for bit), and whose no-earthquake
# points are the same scenario for every record (the record's seed only changes the earthquake):
# copy those rows into TARGET_DIR/points.csv (where missing) instead of running them again. The
# sweep checks each row against its own point (speed, intensity, record, seed) when it resumes.
seed_records() { # seed_records SOURCE_DIR TARGET_DIR R_TARGET [R_SOURCE, default 1]
    local single=$1/points.csv target=$2 r=$3 rs=${4:-1}
    [ -f "$single" ] || return 0
    mkdir -p "$target"
    [ -f "$target/points.csv" ] || head -1 "$single" > "$target/points.csv"
    awk -F, -v R="$r" -v RS_="$rs" -v T="$target/points.csv" '
        BEGIN { while ((getline l < T) > 0) { split(l, f, ","); have[f[1]] = 1 } }
        NR == 1 { next }
        {
            rest = $0; for (k = 0; k < 6; k++) rest = substr(rest, index(rest, ",") + 1)
            p = int($1 / RS_); rec = $5 + 0; base = $6 - rec
            if ($3 + 0 == 0) { if (rec != 0) next; k0 = 0; k1 = R - 1 } else { if (rec >= R) next; k0 = rec; k1 = rec }
            for (k = k0; k <= k1; k++) {
                idx = p * R + k
                if (!(idx in have)) { print idx "," $2 "," $3 "," $4 "," k "," (base + k) "," rest >> T; have[idx] = 1 }
            }
        }' "$single"
}

sweep() { # sweep NAME [options]: examples/seed/alverca_NAME.toml into RUNS/NAME
    local name=$1; shift
    log "sweep $name"
    nice -n 19 "$RB" sweep "$SEED/alverca_$name.toml" --out "$RUNS/$name" --jobs "$JOBS" "$@" || log "sweep $name: exit status $?"
}

# ensure_history NAME SPEED AG: the time histories of a point of RUNS/NAME (record 0), for the
# figures: when its points/K/results.csv is missing (a sweep run without --keep-histories), its row
# is taken out of the table and the sweep runs it again (the same point: the same numbers).
ensure_history() {
    local name=$1 t=$RUNS/$1/points.csv k
    [ -f "$t" ] || return 0
    k=$(awk -F, -v v="$2" -v a="$3" 'NR > 1 && $2 + 0 == v + 0 && $3 + 0 == a + 0 && $5 == 0 { print $1 }' "$t" | head -1)
    if [ -n "$k" ] && [ ! -f "$RUNS/$name/points/$k/results.csv" ]; then
        log "$name: point $k has no time histories: running it again"
        awk -F, -v k="$k" 'NR == 1 || $1 != k' "$t" > "$t.tmp" && mv "$t.tmp" "$t"
        sweep "$name" --keep-histories
    fi
}

# seed_from_chart CHART_TABLE TARGET_DIR AG SPEED...: the chart sweep examples/seed/alverca_2car_chart.toml
# and Table 3 (alverca_table3.toml) share their scenario (alert-limit track, record seed 1): its
# points at a_g = AG and those speeds are Table 3's points, bit for bit (checked at 200 km/h: the same
# row). Copy them (where missing), renumbered as Table 3's points 0, 1, ...
seed_from_chart() {
    local chart=$1 target=$2 ag=$3; shift 3
    [ -f "$chart" ] || return 0
    mkdir -p "$target"
    [ -f "$target/points.csv" ] || head -1 "$chart" > "$target/points.csv"
    local k=0 v
    for v in "$@"; do
        awk -F, -v v="$v" -v a="$ag" -v k="$k" -v T="$target/points.csv" '
            BEGIN { while ((getline l < T) > 0) { split(l, f, ","); have[f[1]] = 1 } }
            NR > 1 && $2 + 0 == v + 0 && $3 + 0 == a + 0 && $5 == 0 && !(k in have) {
                rest = $0; rest = substr(rest, index(rest, ",") + 1); print k "," rest >> T; exit
            }' "$chart"
        k=$((k + 1))
    done
}

sweeps() {
    sweep table2 --keep-histories
    ensure_history table2 350 0
    ensure_history table2 350 1.42
    seed_from_chart docs/alverca_2car_chart_points.csv "$RUNS/table3" 1.05 200 250 300 350
    sweep table3 --keep-histories
    ensure_history table3 200 1.05
    ensure_history table3 350 1.05
    seed_records "$RUNS/table2" "$RUNS/table2_3records" 3
    sweep table2_3records
    seed_records "$RUNS/table3" "$RUNS/table3_3records" 3
    sweep table3_3records
    if [ "${RECORDS7:-0}" = 1 ]; then # EN 1998-1's mean of 7 records: 56 more points
        seed_records "$RUNS/table2_3records" "$RUNS/table2_7records" 7 3
        sweep table2_7records
        seed_records "$RUNS/table3_3records" "$RUNS/table3_7records" 7 3
        sweep table3_7records
    fi
}

# The point directory of a sweep's point at a speed and intensity (record 0).
point_dir() { # point_dir SWEEP SPEED AG
    [ -f "$RUNS/$1/points.csv" ] || { echo "$RUNS/$1/points/none"; return 0; }
    awk -F, -v v="$2" -v a="$3" 'NR > 1 && $2 + 0 == v + 0 && $3 + 0 == a + 0 && $5 == 0 { print $1 }' "$RUNS/$1/points.csv" | head -1 | sed "s|^|$RUNS/$1/points/|"
}

# two_runs OUT TITLE SIGNAL1 SIGNAL2 DIR1 LABEL1 DIR2 LABEL2: one plot of two points' histories
# (left out, with a note, when a point has not been run with its histories yet).
two_runs() {
    local out=$1 title=$2 s1=$3 s2=$4 a=$5 la=$6 b=$7 lb=$8
    if [ ! -f "$a/results.csv" ] || [ ! -f "$b/results.csv" ]; then
        log "$out: not drawn (no time histories in '$a' or '$b' yet)"
        return 0
    fi
    "$RB" plot "$a/results.csv" "$b/results.csv" --label "$la" --label "$lb" --signal "$s1" --signal "$s2" --title "$title" --out "$out"
    rm -f "$out.svg" "$out.csv"   # the page shows the PNG; the series are in the runs
}

figures() {
    mkdir -p "$DOC"
    # Fig. 4: left wheel of the second wheelset, 350 km/h, regular-operation-limit track, no
    # earthquake and T = 310 years.
    two_runs "$DOC/fig4" "Fig. 4: left wheel of the 2nd wheelset, 350 km/h, regular-operation-limit track" \
        train.wheelset[2].left.nadal train.wheelset[2].left.unloading \
        "$(point_dir table2 350 0)" "no earthquake" "$(point_dir table2 350 1.42)" "T = 310 years (a_g = 1.42 m/s²)"
    # Fig. 5: left wheel of the first wheelset, T = 150 years, alert-limit track, 200 and 350 km/h.
    two_runs "$DOC/fig5" "Fig. 5: left wheel of the 1st wheelset, T = 150 years, alert-limit track" \
        train.wheelset[1].left.nadal train.wheelset[1].left.unloading \
        "$(point_dir table3 200 1.05)" "200 km/h" "$(point_dir table3 350 1.05)" "350 km/h"
    # Fig. 6: the running-safety charts (overall and per criterion) of the 40-point alert-limit
    # sweep examples/seed/alverca_2car_chart.toml: its table docs/alverca_2car_chart_points.csv, or
    # RUNS/chart when CHART=1 runs it again (about 40 points of 1-3 minutes).
    if [ "${CHART:-0}" = 1 ]; then
        log "sweep 2car_chart"
        nice -n 19 "$RB" sweep "$SEED/alverca_2car_chart.toml" --out "$RUNS/chart" --jobs "$JOBS"
        "$RB" chart "$RUNS/chart" --out "$DOC/fig6"
    else
        "$RB" chart docs/alverca_2car_chart_points.csv --out "$DOC/fig6"
    fi
    prune_chart "$DOC/fig6"
}

tables() {
    mkdir -p "$DOC"
    # The sweeps' results tables beside the page (what its tables are made from).
    local n
    for n in table2 table3 table2_3records table3_3records table2_7records table3_7records; do
        [ -f "$RUNS/$n/points.csv" ] && cp "$RUNS/$n/points.csv" "$DOC/points_$n.csv"
    done
    python3 - "$RUNS" "$DOC" <<'EOF'
import csv, os, sys
runs, doc = sys.argv[1], sys.argv[2]
# The paper's Tables 2 and 3 (unloading, Prud'homme, Nadal).
paper2 = {0.0: (0.72, 0.37, 0.26), 0.862: (0.76, 0.89, 0.71), 1.05: (0.82, 1.17, 0.70), 1.25: (0.89, 1.35, 1.02), 1.42: (0.89, 1.42, 1.05)}
level = {0.0: "no earthquake", 0.862: "T = 95 years", 1.05: "T = 150 years", 1.25: "T = 225 years", 1.42: "T = 310 years"}
paper3 = {200.0: (0.88, 0.90, 0.75), 250.0: (0.89, 0.95, 0.82), 300.0: (0.90, 0.97, 0.95), 350.0: (1.00, 1.68, 2.64)}
crit = ("unloading", "prudhomme", "nadal")

def rows(name):
    p = os.path.join(runs, name, "points.csv")
    if not os.path.isfile(p):
        return []
    with open(p) as f:
        return [r for r in csv.DictReader(f) if not r["status"].startswith("error")]

def cell(ours, paper, note=""):
    if ours is None:
        return "not run"
    d = (ours - paper) / paper * 100
    flag = " †" if abs(d) > 20 else ""
    return f"{ours:.2f} ({d:+.0f} %){flag}{note}"

def table(name, key, keys, paper, label, head, out):
    one, three, seven = rows(name), rows(name + "_3records"), rows(name + "_7records")
    names = {"unloading": "unloading", "prudhomme": "Prud'homme", "nadal": "Nadal"}
    lines = [f"| {head} | criterion | paper | ours, 1 record | ours, max of 3 records | ours, mean of 7 records |", "|---|---|---|---|---|---|"]
    csvl = [f"{key},criterion,paper,ours_1_record,ours_max_of_3,records_of_3_done,ours_mean_of_7,records_of_7_done"]
    def at(rs, k):
        return [r for r in rs if float(r[key]) == k]
    limits = {"nadal": 0.8, "prudhomme": 1.0, "unloading": 0.9}
    def verdict(rs, n, env):
        # The envelope's verdict (EN 1998-1: the maximum of fewer than 7 records, the mean of 7 or
        # more): unsafe when its value of a criterion is beyond the limit or a record derailed or
        # diverged; and how many records were unsafe on their own.
        if not rs:
            return "not run"
        failed = [r["status"].split(" ")[0] for r in rs if r["status"].startswith(("derailed", "diverged"))]
        over = [c for c in crit if env(float(r[c]) for r in rs) > limits[c]] + sorted(set(failed))
        bad = sum(not r["status"].startswith("safe") for r in rs)
        text = ("unsafe (" + " ".join(over) + ")") if over else "safe"
        if n > 1:
            text += f", {bad} of {len(rs)} records unsafe alone"
        if len(rs) != n:
            text += f" ({len(rs)} of {n} run)"
        return text
    for k in keys:
        o, t, v = at(one, k), at(three, k), at(seven, k)
        for c, pv in zip(crit, paper[k]):
            x1 = float(o[0][c]) if o else None
            x3 = max(float(r[c]) for r in t) if t else None
            x7 = sum(float(r[c]) for r in v) / len(v) if v else None
            n3 = "" if len(t) in (0, 3) else f" ({len(t)} of 3 run)"
            n7 = "" if len(v) in (0, 7) else f" ({len(v)} of 7 run)"
            lines.append(f"| {label(k)} | {names[c]} | {pv:.2f} | {cell(x1, pv)} | {cell(x3, pv, n3)} | {cell(x7, pv, n7)} |")
            csvl.append(",".join(str(z) for z in (k, c, pv, "" if x1 is None else x1, "" if x3 is None else x3, len(t), "" if x7 is None else x7, len(v))))
        mean = lambda xs: (lambda l: sum(l) / len(l))(list(xs))
        lines.append(f"| {label(k)} | *verdict* | | {verdict(o, 1, max)} | {verdict(t, 3, max)} | {verdict(v, 7, mean)} |")
    open(os.path.join(doc, out + ".md"), "w").write("\n".join(lines) + "\n")
    open(os.path.join(doc, out + ".csv"), "w").write("\n".join(csvl) + "\n")

table("table2", "ag", sorted(paper2), paper2, lambda k: f"{level[k]} ({k:g} m/s²)", "seismic level", "table2")
table("table3", "speed_kmh", sorted(paper3), paper3, lambda k: f"{k:.0f} km/h", "speed", "table3")
# Into the page, between <!-- tableN --> and <!-- /tableN -->.
page = os.path.join(os.path.dirname(doc.rstrip("/")), "case-studies.md")
if os.path.isfile(page):
    text = open(page).read()
    for t in ("table2", "table3"):
        a, b = f"<!-- {t} -->", f"<!-- /{t} -->"
        if a in text and b in text:
            md = open(os.path.join(doc, t + ".md")).read()
            text = text[: text.index(a) + len(a)] + "\n" + md + text[text.index(b):]
    open(page, "w").write(text)
EOF
    log "tables in $DOC/table2.md, $DOC/table3.md"
}

# The Volga crosswind study: the extreme scenario (Figs. 8 and 9: the unloading of the first bogie,
# the vertical forces of the first wheelset's wheels, their vertical and lateral displacements
# against the rails) and the running-safety chart (Fig. 10), with its table beside the page.
volga() {
    mkdir -p "$DOC" "$RUNS"
    log "run volga_extreme"
    [ -f "$RUNS/volga_extreme/results.csv" ] || nice -n 19 "$RB" run "$SEED/volga_extreme.toml" --out "$RUNS/volga_extreme"
    "$RB" plot "$RUNS/volga_extreme/results.csv" --signal train.bogie[1].unloading \
        --signal wheelset[1].right.Q --signal wheelset[1].left.Q --out "$DOC/fig8"
    "$RB" plot "$RUNS/volga_extreme/results.csv" --signal wheelset[1].right.dz --signal wheelset[1].left.dz \
        --signal wheelset[1].right.dy --signal wheelset[1].left.dy --out "$DOC/fig9"
    rm -f "$DOC"/fig8.svg "$DOC"/fig8.csv "$DOC"/fig9.svg "$DOC"/fig9.csv   # the series are in the run
    chart_sweep volga_chart "$SEED/volga_chart.toml" "$RUNS/volga_chart" fig10
}

# chart_sweep NAME SWEEP OUT FIG: run the sweep file SWEEP into OUT, copy its table beside the page as
# points_NAME.csv and draw its charts into DOC/FIG (the PNGs the page shows: overall and panels).
chart_sweep() {
    local name=$1 sweep=$2 out=$3 fig=$4
    log "sweep $name"
    nice -n 19 "$RB" sweep "$sweep" --out "$out" --jobs "$JOBS" || log "sweep $name: exit status $?"
    cp "$out/points.csv" "$DOC/points_$name.csv"
    "$RB" chart "$out" --out "$DOC/$fig"
    prune_chart "$DOC/$fig"
}

# prune_chart DIR: keep the overall chart and the panels (the per-criterion charts are in the panels).
prune_chart() {
    rm -f "$1"/*.svg "$1"/chart_nadal.png "$1"/chart_prudhomme.png "$1"/chart_unloading.png
}

# Fig. 10 again with the car's yaw dampers doubled (600 kN·s/m instead of the assumed 300 kN·s/m), the
# property the sensitivity study finds to set the lateral criteria at high speed.
volga_yaw2() {
    local d=$RUNS/volga_chart_yaw2
    mkdir -p "$d" "$DOC"
    local n
    n=$(grep -c '^c = 3.0e5 ' resources/trains/shinkansen_2car.toml || true)
    [ "$n" = 1 ] || { echo "volga_yaw2: expected one 'c = 3.0e5' (the yaw dampers) in shinkansen_2car.toml, found $n" >&2; exit 1; }
    sed 's/^c = 3.0e5 /c = 6.0e5 /' resources/trains/shinkansen_2car.toml > "$d/train.toml"
    sed "s|^file = \"shinkansen_2car\"|file = \"$PWD/$d/train.toml\"|" "$SEED/volga_extreme.toml" > "$d/scenario.toml"
    grep -q "^file = \"$PWD/$d/train.toml\"" "$d/scenario.toml" || { echo "volga_yaw2: could not set the train file" >&2; exit 1; }
    sed 's|^base = "volga_extreme.toml"|base = "scenario.toml"|; s|^description = "Fig. 10: |description = "Fig. 10, yaw dampers x2: |' "$SEED/volga_chart.toml" > "$d/sweep.toml"
    chart_sweep volga_chart_yaw2 "$d/sweep.toml" "$d/out" fig10_yaw2
}

sensitivity() {
    python3 scripts/sensitivity.py --out "$RUNS/sensitivity" --jobs "$JOBS"
}

case "${1:-all}" in
    sweeps) sweeps ;;
    figures) figures ;;
    tables) tables ;;
    volga) volga ;;
    volga_yaw2) volga_yaw2 ;;
    sensitivity) sensitivity ;;
    all) sweeps; figures; tables; volga; volga_yaw2; sensitivity ;;
    *) echo "usage: $0 [all|sweeps|figures|tables|volga|volga_yaw2|sensitivity]" >&2; exit 2 ;;
esac
