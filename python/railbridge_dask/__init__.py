"""Run a railbridge sweep on a dask.distributed cluster.

One task per point: each task runs ``railbridge sweep SWEEP --point K --out DIR`` (the same binary and
the same sweep file as a local ``railbridge sweep``), and the runner gathers the rows into
``DIR/points.csv`` exactly as the local sweep writes it (rows in point order), so ``railbridge chart
DIR`` works on either. Finished points already in ``DIR/points.csv`` are skipped (resume); points that
ended in ``error: ...`` are run again, as by the local sweep.

Usage::

    python -m railbridge_dask SWEEP.toml --out DIR                     # LocalCluster on this machine
    python -m railbridge_dask SWEEP.toml --out DIR --workers 2
    python -m railbridge_dask SWEEP.toml --out DIR --scheduler tcp://host:8786

or from Python with any ``distributed.Client`` (e.g. on a ``dask_jobqueue.SLURMCluster``)::

    from railbridge_dask import run_sweep
    run_sweep("sweep.toml", "out", client=client)
"""

from .runner import list_points, run_point, run_sweep

__all__ = ["list_points", "run_point", "run_sweep"]
