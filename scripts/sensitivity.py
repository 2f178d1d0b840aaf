#!/usr/bin/env python3
"""Sensitivity of the case studies' results to the assumed properties.

For each case (a point of the paper's tables or charts) the script runs the point with its base
properties and with one assumed property changed at a time: the bridge's piers, bearings and track
springs, the car's lateral suspension, the aerodynamic coefficients, the gust parameters and the
irregularity sample. Each run is a one-point `railbridge sweep`, so its row in `points.csv` has the
same columns as the charts' tables, and a rerun skips what is done (the sweeps resume).

    python3 scripts/sensitivity.py [--out runs/sensitivity] [--jobs 2] [--case NAME ...] [--table-only]

Writes OUT/sensitivity.csv and docs/case-studies/sensitivity.md (the table the case-study page shows).
Needs the release binary (`cargo build --release`) and the units (`cargo run --release -p fmu-build`).
Only the Python standard library is used.
"""
from __future__ import annotations

import argparse
import concurrent.futures
import csv
import re
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BIN = ROOT / "target" / "release" / "railbridge"


@dataclass
class Edit:
    """One textual change of a resource file: `pattern` must match exactly `count` times."""

    file: str  # "bridge" or "train"
    pattern: str
    replacement: str | None = None  # the new text, or
    scale: float | None = None  # the factor on group 2 of `pattern` (group 1 kept before it)
    count: int = 1  # matches expected; -1: at least one


@dataclass
class Variant:
    """One changed assumption: resource edits and/or scenario keys."""

    name: str
    what: str
    edits: list[Edit] = field(default_factory=list)
    scenario: dict[str, object] = field(default_factory=dict)


@dataclass
class Case:
    """A point of a table or chart, with the variants run at it."""

    name: str
    title: str
    scenario: str  # relative to ROOT
    speed_kmh: float
    scenario_keys: dict[str, object]
    variants: list[Variant]


# The lateral (second) stiffness of each bearing type, and the vertical (third) one of the rail pads.
BEARING = r"(\[bearings\.[a-z_]+\][^\n]*\nstiffness = \[[^,]+, )([0-9.e+-]+)"
PAD = r"(\[track\.pad\][^\n]*\nstiffness = \[[^,]+, [^,]+, )([0-9.e+-]+)"


def structure_and_train_variants() -> list[Variant]:
    """The bridge, track and car assumptions shared by every case (each file must contain the text)."""
    pier = r"cracked_factor = 0\.5"
    return [
        Variant("piers cracked 0.3", "pier stiffness: cracked factor 0.3 of the gross E·I (base 0.5)",
                [Edit("bridge", pier, "cracked_factor = 0.3", count=-1)]),
        Variant("piers gross 1.0", "pier stiffness: the gross E·I, cracked factor 1.0 (base 0.5)",
                [Edit("bridge", pier, "cracked_factor = 1.0", count=-1)]),
        Variant("bearings lateral x0.1", "bearings' lateral stiffness ×0.1 (no stoppers: 1e8 N/m; base 1e9)",
                [Edit("bridge", BEARING, scale=0.1, count=-1)]),
        Variant("bearings lateral x10", "bearings' lateral stiffness ×10 (base 1e9 N/m)",
                [Edit("bridge", BEARING, scale=10.0, count=-1)]),
        Variant("pads vertical x0.5", "rail pads' vertical stiffness ×0.5 (base 5e8 N/m)",
                [Edit("bridge", PAD, scale=0.5)]),
        Variant("pads vertical x2", "rail pads' vertical stiffness ×2 (base 5e8 N/m)",
                [Edit("bridge", PAD, scale=2.0)]),
        Variant("primary ky x0.5", "car: primary lateral stiffness ×0.5 (base 7.5 MN/m per box)",
                [Edit("train", r"\nky = 7\.5e6", "\nky = 3.75e6")]),
        Variant("primary ky x2", "car: primary lateral stiffness ×2",
                [Edit("train", r"\nky = 7\.5e6", "\nky = 1.5e7")]),
        Variant("yaw dampers x0.5", "car: yaw dampers ×0.5 (base 300 kN·s/m)",
                [Edit("train", r"\nc = 3\.0e5", "\nc = 1.5e5")]),
        Variant("yaw dampers x2", "car: yaw dampers ×2",
                [Edit("train", r"\nc = 3\.0e5", "\nc = 6.0e5")]),
        Variant("irregularity seed 2", "another irregularity sample of the same spectrum and peak (seed 2)",
                scenario={"track.seed": 2}),
        Variant("irregularity seed 3", "another irregularity sample (seed 3)", scenario={"track.seed": 3}),
    ]


def wind_variants() -> list[Variant]:
    """The crosswind assumptions: aerodynamic coefficients (through the reference area) and the gust."""
    return [
        Variant("aero x0.8", "car's aerodynamic forces ×0.8 (reference area 8 m², base 10 m²)",
                [Edit("train", r"\narea = 10\.0 ", "\narea = 8.0 ")]),
        Variant("aero x1.2", "car's aerodynamic forces ×1.2 (reference area 12 m²)",
                [Edit("train", r"\narea = 10\.0 ", "\narea = 12.0 ")]),
        Variant("gust peak 1.6", "gust peak û/ū = 1.60 (amplitude factor 2.43; base 1.70)",
                scenario={"wind.amplitude_factor": 0.60 / 0.2465}),
        Variant("gust peak 1.8", "gust peak û/ū = 1.80 (amplitude factor 3.25)",
                scenario={"wind.amplitude_factor": 0.80 / 0.2465}),
        Variant("gust length 75 m", "gust decay length 75 m (base 150 m)", scenario={"wind.decay_length": 75.0}),
        Variant("gust length 300 m", "gust decay length 300 m", scenario={"wind.decay_length": 300.0}),
        Variant("wind ramp 0.5 s", "wind rise and fall in 0.5 s (base 1 s)", scenario={"wind.ramp": 0.5}),
        Variant("wind ramp 2 s", "wind rise and fall in 2 s", scenario={"wind.ramp": 2.0}),
    ]


def cases() -> list[Case]:
    shared = structure_and_train_variants()
    # On the Volga bridge the lateral car data and the wind matter (the deck's own response is small):
    # the run is 2.5 times longer than an Alverca one, so fewer variants.
    keep = ("primary ky x0.5", "primary ky x2", "yaw dampers x0.5", "yaw dampers x2", "irregularity seed 2")
    car = [v for v in shared if v.name in keep]
    volga = car + [v for v in wind_variants() if v.name not in ("gust length 300 m", "wind ramp 0.5 s")]
    regular_track = Variant("irregularity peak 2.5 mm", "irregularities scaled to the regular-operation limit, 2.5 mm peaks (base 4.5 mm)",
                     scenario={"track.irregularity_peak": 0.0025})
    return [
        Case("table2_350_150y", "Table 2: 350 km/h, regular track, T = 150 years (record 1)",
             "examples/seed/alverca_regular_350.toml", 350.0, {}, shared),
        Case("table3_250_150y", "Table 3: 250 km/h, alert-limit track, T = 150 years (record 1)",
             "examples/seed/alverca_alert_150y.toml", 250.0, {}, shared),
        Case("volga_420_20", "Volga: 420 km/h, mean wind 20 m/s (Figs. 8, 9)",
             "examples/seed/volga_extreme.toml", 420.0, {}, volga),
        Case("volga_420_0", "Volga: 420 km/h, no wind (alert-limit track)",
             "examples/seed/volga_extreme.toml", 420.0, {"wind.mean": 0.0}, car + [regular_track]),
        Case("volga_420_10", "Volga: 420 km/h, mean wind 10 m/s (near the paper's 9 m/s boundary)",
             "examples/seed/volga_extreme.toml", 420.0, {"wind.mean": 10.0}, volga),
    ]


def resource_path(kind: str, name: str) -> Path:
    p = Path(name)
    if p.suffix == ".toml" and p.exists():
        return p
    return ROOT / "resources" / ("bridges" if kind == "bridge" else "trains") / f"{name}.toml"


def apply_edit(text: str, e: Edit, where: str) -> str:
    if e.scale is not None:
        scale = e.scale
        new, n = re.subn(e.pattern, lambda m: f"{m.group(1)}{float(m.group(2)) * scale:.6g}", text)
    else:
        new, n = re.subn(e.pattern, e.replacement or "", text)
    if n == 0 or (e.count > 0 and n != e.count):
        sys.exit(f"sensitivity: {where}: expected {'at least one' if e.count < 0 else e.count} match of "
                 f"{e.pattern!r}, found {n}: the resource file changed, update scripts/sensitivity.py")
    return new


def toml_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def write_toml(d: dict[str, object], path: Path) -> None:
    lines = [f"{k} = {toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    for k, v in d.items():
        if isinstance(v, dict):
            lines.append(f"\n[{k}]")
            lines += [f"{kk} = {toml_value(vv)}" for kk, vv in v.items()]
    path.write_text("\n".join(lines) + "\n")


def prepare(case: Case, v: Variant | None, out: Path) -> tuple[str, Path]:
    """Write the variant's resource files, scenario and one-point sweep; return (label, sweep dir)."""
    label = v.name if v else "base"
    slug = re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_")
    d = out / case.name / slug
    d.mkdir(parents=True, exist_ok=True)
    scen = tomllib.loads((ROOT / case.scenario).read_text())
    keys = dict(case.scenario_keys)
    if v:
        keys.update(v.scenario)
    for kind in ("bridge", "train"):
        edits = [e for e in (v.edits if v else []) if e.file == kind]
        if not edits:
            continue
        src = resource_path(kind, scen[kind]["file"])
        text = src.read_text()
        for e in edits:
            text = apply_edit(text, e, f"{case.name}/{label}: {src.relative_to(ROOT)}")
        dst = d / f"{kind}.toml"
        dst.write_text(text)
        scen[kind]["file"] = str(dst)
    for k, val in keys.items():
        sec, key = k.split(".", 1)
        scen.setdefault(sec, {})[key] = val
    scen["description"] = f"{case.title}; {label}"
    write_toml(scen, d / "scenario.toml")
    (d / "sweep.toml").write_text(
        f'description = "sensitivity: {case.name}, {label}"\nbase = "scenario.toml"\nrecords = 1\n\n'
        f"[axes]\nspeed_kmh = [{case.speed_kmh!r}]\n")
    return label, d


def run_one(d: Path) -> dict[str, str]:
    done = d / "out" / "points.csv"
    if not (done.exists() and len(done.read_text().splitlines()) >= 2):
        r = subprocess.run([str(BIN), "sweep", str(d / "sweep.toml"), "--out", str(d / "out"), "--jobs", "1"],
                           cwd=ROOT, capture_output=True, text=True)
        if r.returncode != 0:
            return {"status": f"error: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}"}
    rows = list(csv.DictReader(done.open()))
    return rows[0] if rows else {"status": "error: no row"}


CRITERIA = ("nadal", "prudhomme", "unloading", "lift")


def rel(x: str, base: str) -> str:
    try:
        a, b = float(x), float(base)
    except ValueError:
        return ""
    return f"{(a - b) / b * 100:+.0f} %" if b else ""


def fmt(x: str, crit: str) -> str:
    try:
        v = float(x)
    except ValueError:
        return "–"
    return f"{v * 1e3:.1f} mm" if crit == "lift" else f"{v:.2f}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/sensitivity")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--case", action="append", help="only these cases (default: all)")
    ap.add_argument("--table-only", action="store_true", help="only collect what has been run")
    a = ap.parse_args()
    if not BIN.exists():
        sys.exit(f"sensitivity: {BIN} not found: run `cargo build --release` first")
    out = (ROOT / a.out).resolve()
    chosen = [c for c in cases() if not a.case or c.name in a.case]
    if a.case and len(chosen) != len(a.case):
        sys.exit(f"sensitivity: unknown case in {a.case}; expected some of {[c.name for c in cases()]}")
    jobs = [(c, *prepare(c, v, out)) for c in chosen for v in [None, *c.variants]]
    results: dict[tuple[str, str], dict[str, str]] = {}
    if a.table_only:
        for c, label, d in jobs:
            f = d / "out" / "points.csv"
            rows = list(csv.DictReader(f.open())) if f.exists() else []
            results[(c.name, label)] = rows[0] if rows else {"status": "not run"}
    else:
        with concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as ex:
            futs = {ex.submit(run_one, d): (c.name, label) for c, label, d in jobs}
            for i, f in enumerate(concurrent.futures.as_completed(futs), 1):
                results[futs[f]] = f.result()
                print(f"[{i}/{len(jobs)}] {futs[f][0]} / {futs[f][1]}: {results[futs[f]].get('status', '?')}", flush=True)
    write_tables(chosen, results, out)


def write_tables(chosen: list[Case], results: dict[tuple[str, str], dict[str, str]], out: Path) -> None:
    with (out / "sensitivity.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case", "variant", "what", *CRITERIA, "status"])
        for c in chosen:
            for v in [None, *c.variants]:
                r = results.get((c.name, v.name if v else "base"), {})
                w.writerow([c.name, v.name if v else "base", v.what if v else "base", *(r.get(k, "") for k in CRITERIA), r.get("status", "")])
    md = []
    for c in chosen:
        base = results.get((c.name, "base"), {})
        md += [f"**{c.title}**", "", "| assumption changed | Nadal | Prud'homme | unloading | largest lift | verdict |", "|---|---|---|---|---|---|"]
        for v in [None, *c.variants]:
            r = results.get((c.name, v.name if v else "base"), {})
            cells = [f"{fmt(r.get(k, ''), k)}" + (f" ({rel(r.get(k, ''), base.get(k, ''))})" if v and rel(r.get(k, ''), base.get(k, '')) else "") for k in CRITERIA]
            md.append(f"| {v.what if v else '*base (as in the tables)*'} | " + " | ".join(cells) + f" | {r.get('status', 'not run')} |")
        md.append("")
    dst = ROOT / "docs" / "case-studies" / "sensitivity.md"
    dst.write_text("\n".join(md))
    print(f"wrote {out / 'sensitivity.csv'} and {dst.relative_to(ROOT)}")
    # Into the case-study page, between <!-- sensitivity --> and <!-- /sensitivity -->.
    page = ROOT / "docs" / "case-studies.md"
    text = page.read_text()
    a, b = "<!-- sensitivity -->", "<!-- /sensitivity -->"
    if a in text and b in text:
        head, rest = text.split(a, 1)
        page.write_text(head + a + "\n" + "\n".join(md) + b + rest.split(b, 1)[1])
        print(f"updated {page.relative_to(ROOT)}")


if __name__ == "__main__":
    main()
