"""The packed train unit (dist/train.fmu) through fmpy: package validation, the 75 exports, variables,
static equilibrium on rigid track with the rail-motion inputs left at zero, FMU state round trip and
serialization, and bad calls."""

import os
import pathlib
import re
import shutil
import subprocess
import tempfile
import zipfile

import fmpy
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from conftest import Unit

ROOT = pathlib.Path(__file__).resolve().parents[2]
TRAIN_FMU = pathlib.Path(os.environ.get("RAILBRIDGE_TRAIN_FMU", ROOT / "dist" / "train.fmu"))
G = 9.80665
CAR_MASS = 41750.0 + 2 * 3040.0 + 4 * 1780.0  # kg, resources/trains/shinkansen.toml
FMI3_ERROR = 3


@pytest.fixture(scope="module")
def train_fmu():
    if not TRAIN_FMU.is_file():
        pytest.fail(f"{TRAIN_FMU} is missing: run `cargo run --release -p fmu-build` first")
    return str(TRAIN_FMU)


@pytest.fixture(scope="module")
def train_dir(train_fmu):
    d = tempfile.mkdtemp(prefix="train_fmu_")
    extract(train_fmu, d)
    yield d
    shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="module")
def train_md(train_fmu):
    return read_model_description(train_fmu)


@pytest.fixture
def make_train(train_dir, train_md):
    made = []

    def make(**kw):
        u = Unit(train_dir, train_md, **kw)
        made.append(u)
        return u

    yield make
    for u in made:
        try:
            u.free()
        except Exception:
            pass


def set_string(u, name, value):
    u.fmu.setString([u.vr[name]], [value])


CONTACT = os.environ.get("RAILBRIDGE_TRAIN_CONTACT", "profiles")


def one_car(u, speed=350 / 3.6):
    """Parameters for one Shinkansen car on perfect rigid track."""
    set_string(u, "train.file", "shinkansen")
    set_string(u, "contact.model", CONTACT)
    u.set({"speed": speed, "x_start": 10.0})


def test_validate_fmu_reports_no_problem(train_fmu):
    assert validate_fmu(train_fmu) == []


def test_archive_layout_and_resources(train_fmu):
    with zipfile.ZipFile(train_fmu) as z:
        names = z.namelist()
    assert "modelDescription.xml" in names
    assert "binaries/x86_64-linux/train.so" in names
    for f in ["resources/trains/shinkansen.toml", "resources/trains/shinkansen_4car.toml", "resources/aero/default.csv"]:
        assert f in names, f


def test_nm_lists_all_75_functions(train_dir):
    header = os.path.join(os.path.dirname(fmpy.__file__), "c-code", "fmi3Functions.h")
    with open(header) as f:
        expected = set(re.findall(r"^FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", f.read(), re.M))
    assert len(expected) == 75
    so = os.path.join(train_dir, "binaries", "x86_64-linux", "train.so")
    out = subprocess.run(["nm", "-D", "--defined-only", so], check=True, capture_output=True, text=True).stdout
    exported = {line.split()[-1] for line in out.splitlines() if line.split() and line.split()[-1].startswith("fmi3")}
    assert expected == exported


def test_interface_variables(train_md):
    cs = train_md.coSimulation
    assert cs.modelIdentifier == "train"
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate and cs.canHandleVariableCommunicationStepSize
    assert train_md.variableNamingConvention == "structured"
    v = {x.name: x for x in train_md.modelVariables}
    for k in (1, 16):
        assert v[f"wheelset[{k}].x"].causality == "output"
        for s in ("left", "right"):
            for q in ("Fx", "Fy", "Fz", "Mx", "Q", "Y", "nadal", "dy", "dz"):
                assert v[f"wheelset[{k}].{s}.{q}"].causality == "output", (k, s, q)
            for q in ("uy", "uz", "rx", "vy", "vz", "wx"):
                assert v[f"wheelset[{k}].{s}.{q}"].causality == "input", (k, s, q)
        assert v[f"wheelset[{k}].prudhomme"].causality == "output"
    assert "wheelset[17].x" not in v
    for n in ("ground.ay", "ground.az", "car[1].wind.u", "car[4].wind.u"):
        assert v[n].causality == "input", n
    for n in ("speed", "x_start", "train.file", "irregularity.seed", "irregularity.peak", "irregularity.file", "friction", "time_step"):
        assert v[n].causality == "parameter", n
    for n in ("train.Q0", "max.nadal", "max.prudhomme", "max.unloading", "bogie[1].unloading", "bogie[8].unloading"):
        assert v[n].causality == "output", n


def test_static_equilibrium_on_rigid_track(make_train):
    u = make_train(name="static")
    one_car(u)
    u.init()
    q0 = u.get("train.Q0")[0]
    assert abs(q0 - CAR_MASS * G / 8) < 1e-6 * q0
    qs = [u.get(f"wheelset[{k}].{s}.Q")[0] for k in range(1, 5) for s in ("left", "right")]
    assert abs(sum(qs) - CAR_MASS * G) < 1e-3 * CAR_MASS * G
    for q in qs:
        assert abs(q - q0) < 1e-3 * q0
    # Fz on the rail is the pressing force, negative.
    fz = [u.get(f"wheelset[{k}].{s}.Fz")[0] for k in range(1, 5) for s in ("left", "right")]
    assert all(f < 0 for f in fz)
    # Positions: wheelset 1 at x_start, then 2.5, 17.5, 20 m behind; absent wheelsets far away.
    xs = u.get(*[f"wheelset[{k}].x" for k in range(1, 6)])
    assert [round(x, 9) for x in xs[:4]] == [10.0, 7.5, -7.5, -10.0]
    assert xs[4] < -1e5
    # Rigid smooth track, zero rail inputs: 0.2 s later nothing has moved (to 1e-4 Q0: the static
    # solution's tolerance and the unbalanced residual of the free longitudinal mode).
    for _ in range(20):
        u.step(0.01)
    qs2 = [u.get(f"wheelset[{k}].{s}.Q")[0] for k in range(1, 5) for s in ("left", "right")]
    assert max(abs(a - b) for a, b in zip(qs, qs2)) < 1e-4 * q0
    x1 = u.get("wheelset[1].x")[0]
    assert abs(x1 - (10.0 + 350 / 3.6 * 0.2)) < 1e-9
    assert u.get("max.unloading")[0] < 1e-4 and u.get("max.prudhomme")[0] < 1e-6


def drive(u, k0, n, outs, h=0.005):
    vr = u.vr
    ins = [vr["wheelset[1].left.uy"], vr["wheelset[2].right.uz"], vr["ground.ay"], vr["car[1].wind.u"]]
    rows = []
    for k in range(k0, k0 + n):
        t1 = (k + 1) * h
        u.fmu.setFloat64(ins, [1e-4 * (t1 % 0.3), -2e-4 * (t1 % 0.2), 0.3 * ((k % 7) - 3), 5.0 * (k % 3)])
        u.fmu.doStep(k * h, h)
        rows.append(list(u.fmu.getFloat64([vr[o] for o in outs])))
    return rows


def test_state_round_trip_is_bit_identical(make_train, train_md):
    outs = [v.name for v in train_md.modelVariables if v.causality == "output"]
    u = make_train(name="roundtrip")
    one_car(u)
    u.init()
    drive(u, 0, 10, outs)
    s = u.fmu.getFMUState()
    first = drive(u, 10, 20, outs)
    u.fmu.setFMUState(s)
    again = drive(u, 10, 20, outs)
    assert first == again
    assert max(abs(r[outs.index("wheelset[1].left.Fy")]) for r in first) > 0
    # Serialized into a fresh instance.
    data = u.fmu.serializeFMUState(s)
    fresh = make_train(name="fresh")
    s2 = fresh.fmu.deserializeFMUState(data)
    fresh.fmu.setFMUState(s2)
    assert drive(fresh, 10, 20, outs) == first
    fresh.fmu.freeFMUState(s2)
    u.fmu.freeFMUState(s)


def test_bad_train_file_names_the_file(make_train):
    u = make_train(name="badfile")
    set_string(u, "train.file", "no_such_train")
    with pytest.raises(FMICallException) as e:
        u.init()
    assert e.value.status == FMI3_ERROR
    msgs = " ".join(m for _, m in u.messages)
    assert "train.file" in msgs and "no_such_train" in msgs, msgs


def test_do_step_before_initialization_and_unknown_vr(make_train):
    u = make_train(name="early")
    with pytest.raises(FMICallException):
        u.fmu.doStep(0.0, 1e-3)
    assert "fmi3DoStep" in u.last_message()
    u.fmu.reset()
    one_car(u)
    u.init()
    u.step(1e-3)  # alive after the error and the reset
    with pytest.raises(FMICallException):
        u.fmu.getFloat64([987654])
    assert "987654" in u.last_message()


def test_train_archive_refuses_the_bridge_token(train_dir, train_md, bridge_md):
    """The one library serves both units, but train.fmu's copy only the token its own model description
    declares (resources/instantiationToken.txt, written by fmu-build)."""
    from fmpy.fmi3 import FMU3Slave

    with open(os.path.join(train_dir, "resources", "instantiationToken.txt")) as f:
        assert f.read().strip() == train_md.guid
    messages = []

    def log(env, status, category, message):
        messages.append(message.decode("utf-8"))

    fmu = FMU3Slave(guid=bridge_md.guid, unzipDirectory=train_dir, modelIdentifier="train", instanceName="other")
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(loggingOn=True, logMessage=log)
    assert any(
        f"expected instantiationToken = {train_md.guid} (unit train" in m and f"but was {bridge_md.guid} (unit bridge)" in m and "load bridge.fmu" in m
        for m in messages
    ), messages
    fmu.freeLibrary()
