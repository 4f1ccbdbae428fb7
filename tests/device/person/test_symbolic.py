"""The CasADi equations of the collocation NLP agree with the numpy forms they copy."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from device.model.geometry import Geometry
from device.model.kinematics import FloatArray
from device.model.kinematics import forward as np_forward
from device.model.limits import ActuatorLimits
from device.motion.schedule import schedule_from_angles
from device.motion.statics import GRAVITY, SeatLoad, thrust_profile
from device.person.body import BodyProfile
from device.person.sts_model import SegmentModel, inverse_dynamics
from device.person.symbolic import (
    BodyParams,
    GeometryParams,
    forward,
    seat_statics,
    symbols,
)
from device.person.symbolic import inverse_dynamics as sym_dynamics

GEOMETRIES = [
    Geometry(),
    Geometry(shank_link_m=0.42, ankle_spacer_mm=27, thigh_length_m=0.45, slider_setback_m=0.18),
]


def _postures(n: int = 60) -> tuple[FloatArray, FloatArray]:
    rng = np.random.default_rng(7)
    shank = np.asarray(np.radians(rng.uniform(62, 95, n)), dtype=np.float64)
    return shank, np.asarray(np.radians(rng.uniform(90, 182, n)), dtype=np.float64)


def _geometry_function(outputs: list[str]) -> tuple[ca.Function, ca.SX]:
    gp = GeometryParams(*symbols(GeometryParams, "g"))
    q = ca.SX.sym("q", 2)
    state = forward(q[0], q[1], gp)
    return ca.Function(
        "f", [q, ca.vertcat(*vars(gp).values())], [getattr(state, o) for o in outputs]
    ), q


@pytest.mark.parametrize("geometry", GEOMETRIES)
def test_forward_map_agrees_with_the_numpy_kinematics(geometry: Geometry) -> None:
    names = [
        "knee_x",
        "knee_y",
        "hip_x",
        "hip_y",
        "slider_x",
        "slider_y",
        "main_length",
        "main_angle",
        "sub_length",
    ]
    fn, _ = _geometry_function([*names, "knee_turn", "sub_signed"])
    shank, thigh = _postures()
    ref = np_forward(shank, thigh, geometry)
    p = GeometryParams.values(geometry)
    for i in range(shank.size):
        out = [float(v) for v in fn([shank[i], thigh[i]], p)]
        for name, value in zip(names, out, strict=False):
            assert value == pytest.approx(float(getattr(ref, name)[i]), abs=1e-12), name
        turn, signed = out[-2], out[-1]
        margin = min(turn, np.pi - turn)
        assert margin == pytest.approx(float(ref.singularity_margin[i]), abs=1e-12)
        # the signed chord is L_S on the working branch (α_i ≥ α_0) and negative beyond it
        if ref.main_angle[i] >= geometry.arm_reference_rad:
            assert signed == pytest.approx(float(ref.sub_length[i]), abs=1e-12)
        else:
            assert signed < 0


@pytest.mark.parametrize(("geometry", "payload"), [(GEOMETRIES[0], 0.0), (GEOMETRIES[1], 18.0)])
def test_seat_statics_agree_with_the_numpy_statics(geometry: Geometry, payload: float) -> None:
    shank, thigh = _postures(40)
    limits = ActuatorLimits()
    schedule = schedule_from_angles(
        np.arange(40, dtype=np.float64) * 0.01, shank, thigh, geometry, limits, 10
    )
    load = SeatLoad(payload_kg=payload, seat_mass_kg=5.0)
    ref = thrust_profile(schedule, geometry, load, limits)
    gp = GeometryParams(*symbols(GeometryParams, "g"))
    q = ca.SX.sym("q", 2)
    state = forward(q[0], q[1], gp)
    f_main, f_sub = seat_statics(
        state, gp, ca.SX(payload * GRAVITY), ca.SX(5.0 * GRAVITY), ca.SX(0.5)
    )
    fn = ca.Function("s", [q, ca.vertcat(*vars(gp).values())], [f_main, f_sub])
    p = GeometryParams.values(geometry)
    for i in range(shank.size):
        main, sub = (float(v) for v in fn([shank[i], thigh[i]], p))
        assert main == pytest.approx(float(ref.main_force_each_n[i]), rel=1e-9, abs=1e-9)
        assert sub == pytest.approx(float(ref.sub_force_n[i]), rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("support", [0.0, 1.0])
def test_inverse_dynamics_agree_with_the_numpy_model(support: float) -> None:
    model = SegmentModel.for_body(BodyProfile(height_m=1.72, mass_kg=70.0, sex="F"))
    rng = np.random.default_rng(3)
    n = 30
    q = (
        np.radians(rng.uniform(70, 92, n)),
        np.radians(rng.uniform(95, 180, n)),
        np.radians(rng.uniform(50, 95, n)),
    )
    w = tuple(rng.uniform(-1.5, 1.5, n) for _ in range(3))
    e = tuple(rng.uniform(-4, 4, n) for _ in range(3))
    ref = inverse_dynamics(model, q, (w[0], w[1], w[2]), (e[0], e[1], e[2]), np.full(n, support))
    bp = BodyParams(*symbols(BodyParams, "b"))
    x = ca.SX.sym("x", 10)
    loads = sym_dynamics(bp, (x[0], x[1], x[2]), (x[3], x[4], x[5]), (x[6], x[7], x[8]), x[9])
    fn = ca.Function(
        "d",
        [x, ca.vertcat(*vars(bp).values())],
        [loads.ankle_moment, loads.knee_moment, loads.hip_moment, loads.ground_y, loads.com_x],
    )
    p = BodyParams.values(model)
    for i in range(n):
        args = [q[0][i], q[1][i], q[2][i], w[0][i], w[1][i], w[2][i], e[0][i], e[1][i], e[2][i]]
        ankle, knee, hip, fgy, com = (float(v) for v in fn([*args, ref.seat_force[i]], p))
        assert ankle == pytest.approx(float(ref.ankle_moment[i]), abs=1e-9)
        assert knee == pytest.approx(float(ref.knee_moment[i]), abs=1e-9)
        assert hip == pytest.approx(float(ref.hip_moment[i]), abs=1e-9)
        assert com == pytest.approx(float(ref.com_x[i]), abs=1e-12)
        if fgy > 1e-9:
            assert ankle / fgy == pytest.approx(float(ref.cop_x[i]), abs=1e-9)
