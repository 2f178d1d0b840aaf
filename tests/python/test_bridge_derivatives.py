"""fmi3GetDirectionalDerivative of bridge.fmu through fmpy: the derivative of the last step's outputs
with respect to the wheel forces and the ground acceleration that step took, against central finite
differences of whole steps repeated from a saved FMU state; the unit's declarations (fmpy's model
description checks) and the calls it refuses."""

import zipfile
from xml.etree import ElementTree

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

V = 250 / 3.6  # m/s, train speed
H = 1e-3  # s, communication step
LAGS = (0.0, 2.5, 17.5, 20.0)  # m behind the first wheelset (one car)
Q = 8.5e4  # N, vertical wheel force on each rail


def loads(u, t):
    names, vals = [], []
    for k, lag in enumerate(LAGS, start=1):
        names += [f"wheelset[{k}].x", f"wheelset[{k}].left.Fz", f"wheelset[{k}].right.Fz", f"wheelset[{k}].left.Fy"]
        vals += [12.0 + V * t - lag, -Q, -Q * 1.05, 4e3 * np.sin(30 * t)]
    return [u.vr[n] for n in names], vals


def started(make_bridge, file):
    u = make_bridge(name=f"dd_{file or 'v1'}")
    if file:
        u.fmu.setString([u.vr["bridge.file"]], [file])
    u.fmu.enterInitializationMode(startTime=0.0)
    vrs, vals = loads(u, 0.0)
    u.fmu.setFloat64(vrs, vals)
    u.fmu.exitInitializationMode()
    for k in range(20):
        vrs, vals = loads(u, (k + 1) * H)
        u.fmu.setFloat64(vrs, vals)
        u.fmu.doStep(k * H, H)
    return u


def test_the_bridge_declares_directional_derivatives_and_fmpy_accepts_the_description(bridge_fmu):
    md = read_model_description(bridge_fmu)
    # (fmpy does not read the FMI 3 capability flag: read it from the archive's description.)
    with zipfile.ZipFile(bridge_fmu) as z:
        cs = ElementTree.fromstring(z.read("modelDescription.xml")).find("CoSimulation")
    assert cs.get("providesDirectionalDerivatives") == "true"
    constant = {u.variable.name for u in md.outputs if u.dependencies == []}
    assert constant == {f"mode[{i}].f" for i in range(1, 7)}
    assert validate_fmu(bridge_fmu) == []


@pytest.mark.parametrize("file", ["alverca", ""])
@pytest.mark.parametrize("with_ground", [False, True])
def test_directional_derivative_matches_central_differences_of_repeated_steps(make_bridge, bridge_md, file, with_ground):
    """Wheel forces alone take the FE bridge's solved columns, with the ground acceleration a step
    from rest: both against the differences."""
    u = started(make_bridge, file)
    outs = [v.name for v in bridge_md.modelVariables if v.causality == "output" and (v.name.startswith("wheelset[") or ".mid." in v.name)]
    out_vr = [u.vr[n] for n in outs]
    knowns = ["wheelset[1].left.Fz", "wheelset[2].right.Fy", "wheelset[3].left.Mx", "wheelset[1].right.Fx"] + ["ground.az"] * with_ground
    seed = [1.0, 0.7, -0.4, 0.3] + [1e-4] * with_ground
    known_vr = [u.vr[n] for n in knowns]
    k = 20
    vrs, base = loads(u, (k + 1) * H)
    s = u.fmu.getFMUState()

    def step_with(delta):
        u.fmu.setFMUState(s)
        u.fmu.setFloat64(vrs, base)
        now = dict(zip(known_vr, u.fmu.getFloat64(known_vr)))
        u.fmu.setFloat64(known_vr, [now[v] + delta * sd for v, sd in zip(known_vr, seed)])
        u.fmu.doStep(k * H, H)
        return np.array(u.fmu.getFloat64(out_vr))

    delta = 50.0  # N (the response is linear: the difference is exact but for round-off)
    plus = step_with(delta)
    dd = np.array(u.fmu.getDirectionalDerivative(out_vr, known_vr, seed))
    minus = step_with(-delta)
    fd = (plus - minus) / (2 * delta)
    scale = np.max(np.abs(fd))
    assert scale > 0
    # The response is linear: the central difference is exact but for the round-off of the outputs
    # (about 1e-16 of a 17 t wheel's deflection, divided by 2·delta).
    err = np.max(np.abs(dd - fd))
    print(f"{file or 'v1 span'} (ground {with_ground}): max |DD - FD| = {err:.3e}, max |FD| = {scale:.3e}, relative {err / scale:.2e}")
    assert err <= 1e-6 * scale
    # Rail outputs of the wheelset loaded by the seed move, a wheelset far away hardly
    assert np.max(np.abs(dd[[i for i, n in enumerate(outs) if n.startswith("wheelset[1].")]])) > 0
    u.fmu.freeFMUState(s)


def test_derivatives_refused_before_a_step_and_for_positions(make_bridge):
    out = [None]
    for case in ("before a step", "position"):
        u = make_bridge(name=f"dd_refused_{case[0]}")
        u.fmu.enterInitializationMode(startTime=0.0)
        u.fmu.exitInitializationMode()
        out = [u.vr["wheelset[1].left.uz"]]
        if case == "before a step":
            with pytest.raises(Exception):
                u.fmu.getDirectionalDerivative(out, [u.vr["wheelset[1].left.Fz"]], [1.0])
            assert "after fmi3DoStep" in u.last_message()
        else:
            u.fmu.doStep(0.0, H)
            with pytest.raises(Exception):
                u.fmu.getDirectionalDerivative(out, [u.vr["wheelset[1].x"]], [1.0])
            assert "wheelset[1].x" in u.last_message() and "nonlinearly" in u.last_message()
