"""The dask runner of railbridge sweeps (see the package docstring)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Callable, Optional


class SweepError(RuntimeError):
    """A point or the sweep could not be run (the message names the point and the cause)."""


def find_binary(binary: Optional[str] = None) -> str:
    """The railbridge binary: ``binary``, else ``$RAILBRIDGE``, else ``railbridge`` on the PATH."""
    b = binary or os.environ.get("RAILBRIDGE") or shutil.which("railbridge")
    if not b:
        raise SweepError("no railbridge binary: pass binary=..., set RAILBRIDGE or put railbridge on the PATH")
    return str(b)


def list_points(sweep: str, binary: Optional[str] = None, cwd: Optional[str] = None) -> list[int]:
    """Numbers of the sweep's points (``railbridge sweep SWEEP --list``)."""
    p = subprocess.run([find_binary(binary), "sweep", str(sweep), "--list"], capture_output=True, text=True, cwd=cwd)
    if p.returncode != 0:
        raise SweepError(f"{sweep}: {p.stderr.strip() or p.stdout.strip()}")
    lines = p.stdout.strip().splitlines()[1:]
    return [int(line.split(",", 1)[0]) for line in lines if line]


def run_point(sweep: str, k: int, out: str, binary: Optional[str] = None, cwd: Optional[str] = None, keep_histories: bool = False) -> tuple[str, str]:
    """Run point ``k`` (one task): its (header, row) of the results table."""
    cmd = [find_binary(binary), "sweep", str(sweep), "--point", str(k), "--out", str(out)]
    if keep_histories:
        cmd.append("--keep-histories")
    p = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    row_file = Path(cwd or ".") / out / "points" / str(k) / "row.csv"
    if p.returncode != 0 or not row_file.is_file():
        raise SweepError(f"point {k}: railbridge exited with {p.returncode}: {p.stderr.strip()}")
    header, row = row_file.read_text().splitlines()[:2]
    return header, row


def _index(row: str) -> int:
    return int(row.split(",", 1)[0])


def _status(row: str) -> str:
    # The status is the last field; it may be quoted (it then holds a comma).
    if row.endswith('"'):
        return row[row.rfind(',"') + 2 : -1]
    return row.rsplit(",", 1)[-1]


def _read_table(path: Path) -> tuple[Optional[str], dict[int, str]]:
    if not path.is_file():
        return None, {}
    text = path.read_text()
    lines = text.split("\n")
    header, body = lines[0], lines[1:]
    if not text.endswith("\n") and body:
        body = body[:-1]  # a line cut by a kill: that point is run again
    rows = {}
    for line in body:
        if line and not _status(line).startswith("error"):
            rows[_index(line)] = line
    return header, rows


def _write_table(path: Path, header: str, rows: dict[int, str]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    tmp.write_text(header + "\n" + "".join(rows[k] + "\n" for k in sorted(rows)))
    os.replace(tmp, path)


def run_sweep(
    sweep: str,
    out: str,
    client=None,
    scheduler: Optional[str] = None,
    workers: Optional[int] = None,
    binary: Optional[str] = None,
    cwd: Optional[str] = None,
    keep_histories: bool = False,
    on_point: Optional[Callable[[int, str], None]] = None,
) -> Path:
    """Run every point of ``sweep`` not yet in ``out/points.csv`` on a dask cluster; returns the table.

    ``client``: a ``distributed.Client`` to use; else one on ``scheduler`` (an address); else a
    ``LocalCluster`` with ``workers`` single-threaded worker processes (default: one per core). Each
    finished row is appended to the table at once (a kill loses no finished point); at the end the
    table is rewritten in point order. Paths are relative to ``cwd`` (default: the current folder),
    which must be the same on every worker (a shared file system on a real cluster).
    """
    from distributed import Client, LocalCluster, as_completed

    cwd = os.path.abspath(cwd or os.getcwd())
    binary = find_binary(binary)
    if os.path.sep in binary:
        binary = os.path.abspath(binary)
    points = list_points(sweep, binary, cwd)
    table = Path(cwd) / out / "points.csv"
    table.parent.mkdir(parents=True, exist_ok=True)
    header, done = _read_table(table)
    todo = [k for k in points if k not in done]
    own = []
    if client is None:
        if scheduler:
            client = Client(scheduler)
        else:
            cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1, processes=True, dashboard_address=None)
            own.append(cluster)
            client = Client(cluster)
        own.insert(0, client)
    failures = []
    try:
        if header is not None:
            _write_table(table, header, done)
        futures = client.map(run_point, [sweep] * len(todo), todo, [out] * len(todo), binary=binary, cwd=cwd, keep_histories=keep_histories, pure=False)
        with_index = {f.key: k for f, k in zip(futures, todo)}
        for fut in as_completed(futures):
            k = with_index[fut.key]
            try:
                h, row = fut.result()
            except Exception as e:  # a point that cannot run is reported; the others go on
                failures.append(f"point {k}: {e}")
                continue
            if header is None:
                header = h
                _write_table(table, header, done)
            elif h != header:
                raise SweepError(f"{table}: written by another sweep (header differs): use another out")
            with open(table, "a") as f:
                f.write(row + "\n")
                f.flush()
                os.fsync(f.fileno())
            done[k] = row
            if on_point:
                on_point(k, row)
        if header is not None:
            _write_table(table, header, done)
    finally:
        for o in own:
            o.close()
    if failures:
        raise SweepError("; ".join(failures))
    return table
