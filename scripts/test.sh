#!/usr/bin/env bash
# The project's test command: Rust tests, the FMU packages, then the fmpy suite in its own venv with
# pinned versions (tests/python/requirements.txt). Needs a Rust toolchain, Python 3.11 with pip, gcc.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

# The units first: the master's integration tests (tests/master_fmu.rs) load dist/*.fmu.
echo "== cargo run --release -p fmu-build"
cargo run --release -p fmu-build

echo "== cargo test --release --workspace"
cargo test --release --workspace

echo "== Python venv with pinned fmpy, pytest and dask"
if [[ ! -x .venv/bin/python ]]; then
  python3 -m venv .venv
fi
.venv/bin/python -m pip install --quiet --disable-pip-version-check -r tests/python/requirements.txt -r tests/python/requirements-dask.txt

echo "== pytest tests/python"
set +e
.venv/bin/python -m pytest tests/python tests/thirdparty -q -rs
rc=$?
set -e
if [[ $rc -eq 5 ]]; then
  echo "pytest collected no tests: that is a failure here" >&2
  exit 1
fi
exit $rc
