"""The dask runner (python/railbridge_dask) on a LocalCluster with 2 workers gives the same
points.csv as the local `railbridge sweep` (every column but the wall time), and resumes."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))
BIN = ROOT / "target" / "release" / "railbridge"

distributed = pytest.importorskip("distributed", reason="dask runner: pip install -r tests/python/requirements-dask.txt")

SCENARIO = """[train]
file = "shinkansen"
speed_kmh = 300
x_start = -5
[track]
irregularity_peak = 0.0045
seed = 2
[bridge]
[earthquake]
ag = 1.0
seed = 3
[run]
stop = 0.15
continue_on_divergence = true
"""

SWEEP = """base = "base.toml"
records = 1
[axes]
speed_kmh = [300, 350]
earthquake.ag = [0, 1.2]
"""


def without_wall(path):
    lines = Path(path).read_text().splitlines()
    w = lines[0].split(",").index("wall_s")

    def drop(line):
        # wall_s is a number column before the status (which may be quoted): split only the head.
        head = line.split(",", w + 1)
        return ",".join(head[:w] + head[w + 1 :])

    return [drop(line) for line in lines]


@pytest.fixture(scope="module")
def binary():
    if not BIN.is_file() or not (ROOT / "dist" / "train.fmu").is_file():
        pytest.fail(f"needs {BIN} and dist/*.fmu: cargo build --release; cargo run --release -p fmu-build")
    return str(BIN)


def test_dask_runner_matches_the_local_sweep(tmp_path, binary):
    from railbridge_dask import run_sweep

    (tmp_path / "base.toml").write_text(SCENARIO)
    (tmp_path / "sweep.toml").write_text(SWEEP)
    env_cwd = str(ROOT)  # the units are at dist/*.fmu relative to the repository
    sweep = str(tmp_path / "sweep.toml")
    local = tmp_path / "local"
    subprocess.run([binary, "sweep", sweep, "--out", str(local), "--jobs", "2"], cwd=env_cwd, check=True, capture_output=True)
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, Client(cluster) as client:
        seen = []
        table = run_sweep(sweep, str(tmp_path / "dask"), client=client, binary=binary, cwd=env_cwd, on_point=lambda k, row: seen.append(k))
        assert sorted(seen) == [0, 1, 2, 3]
        assert without_wall(table) == without_wall(local / "points.csv")
        # Resume: nothing left to run, table unchanged.
        before = Path(table).read_text()
        seen.clear()
        run_sweep(sweep, str(tmp_path / "dask"), client=client, binary=binary, cwd=env_cwd, on_point=lambda k, row: seen.append(k))
        assert seen == [] and Path(table).read_text() == before
    # `railbridge chart` works on the dask runner's output.
    subprocess.run([binary, "chart", str(tmp_path / "dask")], cwd=env_cwd, check=True, capture_output=True)
    assert (tmp_path / "dask" / "chart.png").stat().st_size > 1000


def test_a_broken_sweep_file_is_reported(tmp_path, binary):
    from railbridge_dask.runner import SweepError, list_points

    (tmp_path / "sweep.toml").write_text("base = 'missing.toml'\n[axes]\nspeed_kmh = [300]\n")
    with pytest.raises(SweepError, match="missing.toml: cannot read"):
        list_points(str(tmp_path / "sweep.toml"), binary)
