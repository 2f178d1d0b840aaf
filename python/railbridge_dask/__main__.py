"""``python -m railbridge_dask SWEEP --out DIR [--scheduler ADDR | --workers N] [--binary PATH]``."""

import argparse
import sys

from .runner import SweepError, run_sweep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="railbridge_dask", description="Run a railbridge sweep file on a dask.distributed cluster, one task per point.")
    ap.add_argument("sweep", help="sweep file (TOML), as for `railbridge sweep`")
    ap.add_argument("--out", default="sweep", help="output directory (points.csv, points/K/)")
    ap.add_argument("--scheduler", help="address of a running dask scheduler (default: a LocalCluster)")
    ap.add_argument("--workers", type=int, help="worker processes of the LocalCluster (default: one per core)")
    ap.add_argument("--binary", help="the railbridge binary (default: $RAILBRIDGE or railbridge on the PATH)")
    ap.add_argument("--keep-histories", action="store_true", help="keep each point's time histories")
    a = ap.parse_args(argv)
    n = [0]

    def progress(k, row):
        n[0] += 1
        print(f"point {k} done ({n[0]} this run)", file=sys.stderr)

    try:
        table = run_sweep(a.sweep, a.out, scheduler=a.scheduler, workers=a.workers, binary=a.binary, keep_histories=a.keep_histories, on_point=progress)
    except SweepError as e:
        print(f"railbridge_dask: {e}", file=sys.stderr)
        return 1
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
