"""The personal optimum the robot can run: direct collocation with the robot inside the problem.

The three-segment model (device.person.sts_model) moves on two phases joined at the free
seat-off time s (a fraction of the duration T): N₁ intervals seated (the seat pushes up at the
hip with a force ≥ 0 that is a decision variable; the hip stays within 20 mm of its seated
height) and N₂ free (the centre of pressure inside the foot; the centre of mass over the feet
for the second half of the free phase). States are the three segment angles and rates, the
acceleration is piecewise linear, so each interval is integrated exactly (q cubic): the
100 Hz samples the robot runs are the NLP's own polynomials, not a re-fit.

The robot's limits are constraints at every node and between nodes (positions at 1/3 and 2/3
of each interval, rates at 1/2), in families: main and sub stroke windows, actuator speed (the
tighter of each axis's speed and the pulse rate × δ), the singularity margin, thrust against
speed with the calibrated load model (device.motion.load_model: the concave thrust curve as
the minimum of its lines, |F| and |a| by their sign combinations) and the seat-off balance.
The sub stroke is constrained on the signed chord 2 L_L sin((α_i − α_0)/2), so a movement
cannot pass through the chord's zero between two check points and come back. Cost: the squared
joint moments per kilogram averaged over the movement (device.person.optimal's cost) plus
`actuator_weight` × the squared static actuator forces over their rated thrust, and a small
jerk term.

Every family has one slack (in its own unit: mm, cm/s, degree, % of rated thrust, cm) that is
fixed at 0 for the optimum. When IPOPT finds no run, the same NLP is solved as its phase-1
relaxation, minimising the sum of the slacks: a family whose minimal slack is positive cannot
be met together with the others, and the largest is reported as the binding constraint. The NLP
is built once per (limits, settings) and solved per person with the body, the fitted geometry,
the seat load and T as parameters; it starts from the fitted reference (warm start), so the
same person always gets the same answer.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field

from device.model.geometry import Geometry
from device.model.limits import ActuatorLimits, ThrustCurve
from device.motion.load_model import CALIBRATED, AxisLoadModel, LoadModel
from device.motion.reference import reference_angles_deg
from device.motion.statics import GRAVITY, SeatLoad
from device.motion.trajectory import JointTrajectory
from device.person.body import BodyProfile
from device.person.optimal import (
    SEAT_OFF_BOUNDS,
    SEATED_TRUNK_DEG,
    SHANK_BOUNDS_DEG,
    STANDING_DEG,
    THIGH_BOUNDS_DEG,
    TRUNK_BOUNDS_DEG,
    seated_thigh_deg,
)
from device.person.sts_model import SegmentModel, inverse_dynamics
from device.person.symbolic import (
    BodyParams,
    GeometryParams,
    forward,
    seat_statics,
    symbols,
)
from device.person.symbolic import inverse_dynamics as sym_dynamics

FloatArray = NDArray[np.float64]
_SEAT_LIFT_M = 0.020
_GUESS_SEAT_OFF = 0.35
_GUESS_LEAN_DEG = 35.0


class Family(StrEnum):
    """The constraint families of the robot and of balance; each has one relaxation slack."""

    MAIN_STROKE = "main stroke"
    SUB_STROKE = "sub stroke"
    SPEED = "speed"
    SINGULARITY = "singularity"
    THRUST = "thrust"
    BALANCE = "seat-off balance"


# Unit of each family's slack (the relaxation's objective adds them).
SLACK_UNITS: dict[Family, tuple[float, str]] = {
    Family.MAIN_STROKE: (1e-3, "mm"),
    Family.SUB_STROKE: (1e-3, "mm"),
    Family.SPEED: (1e-2, "cm/s"),
    Family.SINGULARITY: (math.radians(1.0), "°"),
    Family.THRUST: (1e-2, "% of the available thrust"),
    Family.BALANCE: (1e-2, "cm"),
}
FAMILIES: tuple[Family, ...] = tuple(Family)
# Checked between the nodes too: positions at two interior points, rates at the middle.
_POSITIONS = frozenset({Family.MAIN_STROKE, Family.SUB_STROKE, Family.SINGULARITY})
_RATES = frozenset({Family.SPEED, Family.THRUST})


class Outcome(StrEnum):
    """What the solver established for one person."""

    RUN = "run"  # an optimum inside every limit and its planning reserve
    RUN_AT_LIMITS = "run at the limits"  # no run inside the reserves; the relaxation's is a run
    INFEASIBLE = "infeasible"  # the relaxation proved a family binding
    NOT_CONVERGED = "not converged"  # neither: no verdict


class CollocationSettings(BaseModel):
    """Grid, weights, reserves and solver tolerances of the collocation NLP."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    seated_intervals: int = Field(default=6, ge=3, le=60)
    free_intervals: int = Field(default=12, ge=4, le=120)
    actuator_weight: float = Field(default=0.05, ge=0.0)
    jerk_weight: float = Field(default=1e-4, ge=0.0)
    speed_reserve: float = Field(default=0.97, gt=0.0, le=1.0)
    stroke_reserve_m: float = Field(default=0.001, ge=0.0)
    margin_reserve_deg: float = Field(default=0.5, ge=0.0)
    rate_reserve: float = Field(default=0.97, gt=0.0, le=1.0)
    max_iterations: int = Field(default=80, ge=1)
    tolerance: float = Field(default=1e-6, gt=0.0)
    slack_tolerance: float = Field(default=1e-2, gt=0.0, description="in slack units")


class CollocationReport(BaseModel):
    """The solver's verdict, the binding family and the slacks of the relaxation."""

    model_config = ConfigDict(frozen=True)

    outcome: Outcome
    binding: Family | None
    slacks: dict[str, float]  # family → minimal slack in its unit (relaxation only)
    detail: str
    cost: float
    seat_off_s: float
    duration_s: float
    iterations: int
    solver_status: str
    elapsed_s: float


@dataclass(frozen=True)
class CollocationResult:
    """The movement (100 Hz, with trunk; the relaxation's movement when infeasible)."""

    trajectory: JointTrajectory
    report: CollocationReport
    solution: FloatArray  # the NLP's variables, to warm-start a neighbour


@dataclass(frozen=True)
class _Layout:
    """Where each block sits in the NLP's variable vector."""

    n1: int
    n2: int

    @property
    def nodes(self) -> int:
        return self.n1 + self.n2 + 1

    @property
    def size(self) -> int:
        return 9 * self.nodes + (self.n1 + 1) + 1 + len(FAMILIES)

    def split_symbols(self, x: ca.SX) -> tuple[ca.SX, ca.SX, ca.SX, ca.SX, ca.SX, ca.SX]:
        """(q, v, a as 3 × nodes; seat forces; seat-off fraction; slacks) of the symbol vector."""
        n, f0 = self.nodes, 9 * self.nodes
        q, v, a = (ca.reshape(x[i * 3 * n : (i + 1) * 3 * n], 3, n) for i in range(3))
        return q, v, a, x[f0 : f0 + self.n1 + 1], x[f0 + self.n1 + 1], x[f0 + self.n1 + 2 :]

    def split_values(self, x: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, float]:
        """(q, v, a as 3 × nodes; seat-off fraction) of a solution."""
        n = self.nodes
        q, v, a = (x[i * 3 * n : (i + 1) * 3 * n].reshape(n, 3).T for i in range(3))
        return q, v, a, float(x[9 * n + self.n1 + 1])


# Parameter vector: geometry, body, then the scalars below.
_SCALARS = (
    "ankle_height",
    "seated_thigh",
    "hip_y0",
    "duration",
    "payload_n",
    "seat_n",
    "seat_com_fraction",
    "main_min",
    "main_max",
    "sub_min",
    "sub_max",
    "elastic",
)


def _lines(curve: ThrustCurve) -> list[tuple[float, float]]:
    """(a, b) with thrust(|v|) = min over lines of a − b |v| (the curve must be concave)."""
    v, t = curve.speeds_m_s, curve.thrusts_n
    slopes = [(t[i + 1] - t[i]) / (v[i + 1] - v[i]) for i in range(len(v) - 1)]
    if any(b > a + 1e-9 for a, b in itertools.pairwise(slopes)):
        raise ValueError("the collocation NLP needs a concave thrust curve (slopes not rising)")
    return [(t[i] - slopes[i] * v[i], -slopes[i]) for i in range(len(slopes))]


def _axis_rows(
    force: ca.SX,
    accel: ca.SX,
    speed: ca.SX,
    model: AxisLoadModel,
    curve: ThrustCurve,
    reserve: ca.SX,
) -> list[ca.SX]:
    """Rows ≤ 0 in units of the rated thrust: demand − reserve × thrust(|v|), every sign case.

    demand = friction + gain |F| + inertia |a| and thrust(|v|) = min of a − b|v| are exact as
    the maximum over the signs of F, a and v (a term with a zero coefficient needs no case).
    """
    rated = max(curve.thrusts_n)
    rows = []
    for sf in (1.0, -1.0) if model.force_gain > 0 else (0.0,):
        for sa in (1.0, -1.0) if model.inertia_kg > 0 else (0.0,):
            demand = (
                model.friction_n + model.force_gain * sf * force + model.inertia_kg * sa * accel
            )
            for a0, b in _lines(curve):
                for sv in (1.0, -1.0) if b > 0 else (0.0,):
                    rows.append((demand - reserve * (a0 - b * sv * speed)) / rated)
    return rows


@dataclass
class _Build:
    """The symbols and the growing rows, cost and actuator term while the NLP is built."""

    layout: _Layout
    bp: BodyParams
    sc: dict[str, ca.SX]
    p: ca.SX
    q: ca.SX
    v: ca.SX
    a: ca.SX
    seat: ca.SX
    h1: ca.SX
    h2: ca.SX
    robot: ca.Function
    rows: dict[Family, list[ca.SX]]
    hard: list[ca.SX]  # ≤ 0, never relaxed (the seated hip)
    cost: ca.SX
    act: ca.SX

    def interval(self, i: int) -> ca.SX:
        """Length (s) of interval i."""
        return self.h1 if i < self.layout.n1 else self.h2

    def robot_rows(self, qa: ca.SX, va: ca.SX, aa: ca.SX, only: frozenset[Family]) -> ca.SX:
        """Add the rows of the families `only` at one posture; return the actuator term."""
        out = self.robot(qa, va, aa, self.p)
        for fam, block in zip(FAMILIES[:-1], out[:-1], strict=True):
            if fam in only:
                self.rows[fam].append(block)
        return out[-1]


class _Nlp:
    """The NLP of (limits, settings), built once: nlpsol, bounds and the constraint families."""

    def __init__(
        self, limits: ActuatorLimits, settings: CollocationSettings, load_model: LoadModel
    ) -> None:
        self.limits, self.settings = limits, settings
        lay = self.layout = _Layout(settings.seated_intervals, settings.free_intervals)
        gp = GeometryParams(*symbols(GeometryParams, "g"))
        bp = BodyParams(*symbols(BodyParams, "b"))
        self._body_symbols = tuple(vars(bp).values())
        sc = {name: ca.SX.sym(name) for name in _SCALARS}
        p = ca.vertcat(*vars(gp).values(), *vars(bp).values(), *sc.values())
        x = ca.SX.sym("x", lay.size)
        q, v, a, seat, s, slack = lay.split_symbols(x)
        T = sc["duration"]
        b = _Build(
            layout=lay,
            bp=bp,
            sc=sc,
            p=p,
            q=q,
            v=v,
            a=a,
            seat=seat,
            h1=T * s / lay.n1,
            h2=T * (1 - s) / lay.n2,
            robot=self._robot_function(gp, sc, load_model),
            rows={f: [] for f in FAMILIES},
            hard=[],
            cost=ca.SX(0),
            act=ca.SX(0),
        )
        for k in range(lay.nodes):
            self._add_node(b, k)
        cost = b.cost + settings.actuator_weight * b.act
        g, self.lbg, self.ubg = self._assemble(self._defects(b), b.rows, b.hard, slack)
        e = sc["elastic"]
        objective = (1 - e) * cost + e * (ca.sum1(slack) + 1e-3 * cost)
        self.cost_fn = ca.Function("cost", [x, p], [cost])
        opts: dict[str, Any] = {
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": False,
            "ipopt.max_iter": settings.max_iterations,
            "ipopt.tol": settings.tolerance,
            "ipopt.constr_viol_tol": 1e-8,
            "ipopt.mu_strategy": "adaptive",
        }
        self.solver = ca.nlpsol(
            "collocation", "ipopt", {"x": x, "p": p, "f": objective, "g": g}, opts
        )

    @staticmethod
    def _defects(b: _Build) -> ca.SX:
        """Exact integration of the piecewise-linear acceleration, and the end postures at rest."""
        q, v, a, lay = b.q, b.v, b.a, b.layout
        eq: list[ca.SX] = []
        for k in range(lay.nodes - 1):
            h = b.interval(k)
            eq.append(q[:, k + 1] - q[:, k] - h * v[:, k] - h * h / 6 * (2 * a[:, k] + a[:, k + 1]))
            eq.append(v[:, k + 1] - v[:, k] - h / 2 * (a[:, k] + a[:, k + 1]))
        seated = ca.vertcat(
            math.radians(90.0), b.sc["seated_thigh"], math.radians(SEATED_TRUNK_DEG)
        )
        stand = ca.DM(np.radians(STANDING_DEG))
        eq += [q[:, 0] - seated, q[:, -1] - stand, v[:, 0], v[:, -1], a[:, 0], a[:, -1]]
        return ca.vertcat(*eq)

    def _add_node(self, b: _Build, k: int) -> None:
        """Node k: the robot's rows (and between k and k + 1), dynamics, balance and cost."""
        lay, q, v, a = b.layout, b.q, b.v, b.a
        qk, vk, ak = q[:, k], v[:, k], a[:, k]
        act_k = b.robot_rows(qk[0:2], vk[0:2], ak[0:2], frozenset(FAMILIES[:-1]))
        last = k == lay.nodes - 1
        if not last:
            # Between the nodes (q cubic): the positions at a third and two thirds of the
            # interval, the rates at its middle, where a quadratic speed peaks.
            h, dj = b.interval(k), a[0:2, k + 1] - a[0:2, k]
            for frac, only in ((1 / 3, _POSITIONS), (1 / 2, _RATES), (2 / 3, _POSITIONS)):
                t = frac * h
                b.robot_rows(
                    qk[0:2] + vk[0:2] * t + ak[0:2] * t**2 / 2 + dj * t**3 / (6 * h),
                    vk[0:2] + ak[0:2] * t + dj * t**2 / (2 * h),
                    ak[0:2] + dj * frac,
                    only,
                )
            b.cost += (
                self.settings.jerk_weight * ca.sumsqr(a[:, k + 1] - a[:, k]) / h / b.sc["duration"]
            )
        T, bp, sc = b.sc["duration"], b.bp, b.sc
        qt, vt, at = (qk[0], qk[1], qk[2]), (vk[0], vk[1], vk[2]), (ak[0], ak[1], ak[2])
        phases = []
        if k <= lay.n1:
            loads = sym_dynamics(bp, qt, vt, at, b.seat[k])
            hip_y = bp.shank_m * ca.sin(qk[0]) + bp.thigh_m * ca.sin(qk[1])
            b.hard += [hip_y - sc["hip_y0"] - _SEAT_LIFT_M, sc["hip_y0"] - _SEAT_LIFT_M - hip_y]
            phases.append((loads, b.h1, k in (0, lay.n1)))
        if k >= lay.n1:
            loads = sym_dynamics(bp, qt, vt, at, ca.SX(0))
            weight = bp.body_mass_kg * GRAVITY
            cop_moment = loads.ankle_moment - sc["ankle_height"] * loads.ground_x
            b.rows[Family.BALANCE] += [
                (bp.heel_x * loads.ground_y - cop_moment) / weight,
                (cop_moment - bp.toe_x * loads.ground_y) / weight,
            ]
            if k - lay.n1 >= lay.n2 / 2:
                b.rows[Family.BALANCE] += [bp.heel_x - loads.com_x, loads.com_x - bp.toe_x]
            phases.append((loads, b.h2, k in (lay.n1, lay.nodes - 1)))
        for loads, h, end in phases:
            sq = loads.ankle_moment**2 + loads.knee_moment**2 + loads.hip_moment**2
            b.cost += (h / 2 if end else h) * sq / bp.body_mass_kg**2 / T
        wk = ((b.interval(k - 1) if k > 0 else 0) + (0 if last else b.interval(k))) / 2
        b.act += wk * act_k / T

    @staticmethod
    def _assemble(
        eq: ca.SX, rows: dict[Family, list[ca.SX]], hard: list[ca.SX], slack: ca.SX
    ) -> tuple[ca.SX, FloatArray, FloatArray]:
        """g = [defects (= 0); each family − unit × its slack (≤ 0); the hard rows (≤ 0)]."""
        blocks = [eq]
        for i, fam in enumerate(FAMILIES):
            blocks.append(ca.vertcat(*rows[fam]) - SLACK_UNITS[fam][0] * slack[i])
        blocks.append(ca.vertcat(*hard))
        g = ca.vertcat(*blocks)
        n_eq = int(eq.shape[0])
        lbg = np.concatenate((np.zeros(n_eq), np.full(int(g.shape[0]) - n_eq, -np.inf)))
        return g, lbg, np.zeros(int(g.shape[0]))

    def _robot_function(
        self, gp: GeometryParams, sc: dict[str, ca.SX], load_model: LoadModel
    ) -> ca.Function:
        """Rows (≤ 0) of the robot's families and the actuator-load term at one posture.

        Inputs: (shank, thigh), their rates and accelerations, the parameters; the actuator
        lengths' rates and accelerations are exact derivatives of the forward map.
        """
        limits, st = self.limits, self.settings
        qs, vs, acc = ca.SX.sym("q", 2), ca.SX.sym("v", 2), ca.SX.sym("a", 2)
        p = ca.vertcat(*vars(gp).values(), *self._body_symbols, *sc.values())
        state = forward(qs[0], qs[1], gp)
        lengths = ca.vertcat(state.main_length, state.sub_length)
        jac = ca.jacobian(lengths, qs)
        dl = jac @ vs
        ddl = ca.jtimes(dl, qs, vs) + jac @ acc
        # The planning reserves hold for the optimum; the relaxation (elastic = 1) drops them, so
        # its slacks measure how far the bare limits are from being met.
        on = 1 - sc["elastic"]
        r = on * st.stroke_reserve_m
        margin = limits.min_singularity_margin_rad + on * math.radians(st.margin_reserve_deg)
        speed_factor = 1 - on * (1 - st.speed_reserve)
        rate_factor = 1 - on * (1 - st.rate_reserve)
        pulse_cap = limits.pulse_m * limits.max_pulse_freq_hz
        caps = (
            ca.fmin(limits.main.max_speed_m_s * speed_factor, pulse_cap),
            ca.fmin(limits.sub.max_speed_m_s * speed_factor, pulse_cap),
        )
        f_main, f_sub = seat_statics(
            state, gp, sc["payload_n"], sc["seat_n"], sc["seat_com_fraction"]
        )
        main_stroke = ca.vertcat(
            sc["main_min"] + r - state.main_length, state.main_length - sc["main_max"] + r
        )
        sub_stroke = ca.vertcat(
            sc["sub_min"] + r - state.sub_signed, state.sub_signed - sc["sub_max"] + r
        )
        speed = ca.vertcat(dl[0] - caps[0], -dl[0] - caps[0], dl[1] - caps[1], -dl[1] - caps[1])
        singular = ca.vertcat(margin - state.knee_turn, state.knee_turn - (math.pi - margin))
        thrust = ca.vertcat(
            *_axis_rows(f_main, ddl[0], dl[0], load_model.main, limits.main.thrust, rate_factor),
            *_axis_rows(f_sub, ddl[1], dl[1], load_model.sub, limits.sub.thrust, rate_factor),
        )
        act = (f_main / max(limits.main.thrust.thrusts_n)) ** 2 + (
            f_sub / max(limits.sub.thrust.thrusts_n)
        ) ** 2
        return ca.Function(
            "robot", [qs, vs, acc, p], [main_stroke, sub_stroke, speed, singular, thrust, act]
        )

    def bounds(self, elastic: bool) -> tuple[FloatArray, FloatArray]:
        """Variable bounds; the slacks are fixed at 0 unless `elastic`."""
        lay = self.layout
        n = lay.nodes
        lo = np.full(lay.size, -np.inf)
        hi = np.full(lay.size, np.inf)
        for j, b in enumerate((SHANK_BOUNDS_DEG, THIGH_BOUNDS_DEG, TRUNK_BOUNDS_DEG)):
            lo[j : 3 * n : 3] = math.radians(b[0])
            hi[j : 3 * n : 3] = math.radians(b[1])
        f0 = 9 * n
        lo[f0 : f0 + lay.n1 + 1] = 0.0
        lo[f0 + lay.n1 + 1], hi[f0 + lay.n1 + 1] = SEAT_OFF_BOUNDS
        lo[f0 + lay.n1 + 2 :] = 0.0
        hi[f0 + lay.n1 + 2 :] = np.inf if elastic else 0.0
        return lo, hi


_BUILT: dict[str, _Nlp] = {}


def _nlp(limits: ActuatorLimits, settings: CollocationSettings, load_model: LoadModel) -> _Nlp:
    """The NLP for these limits and settings, built on first use (keyed by their JSON)."""
    key = limits.model_dump_json() + settings.model_dump_json() + load_model.model_dump_json()
    if key not in _BUILT:
        _BUILT[key] = _Nlp(limits, settings, load_model)
    return _BUILT[key]


def parameters(
    body: BodyProfile, geometry: Geometry, load: SeatLoad, duration_s: float, elastic: bool
) -> FloatArray:
    """The NLP's parameter vector for one person (order of the symbols in _Nlp)."""
    model = SegmentModel.for_body(body)
    thigh0 = math.radians(seated_thigh_deg(body))
    scal = [
        body.malleolus_height,
        thigh0,
        body.shank + body.thigh * math.sin(thigh0),
        duration_s,
        load.payload_kg * GRAVITY,
        load.seat_mass_kg * GRAVITY,
        load.seat_com_fraction,
        geometry.main_stroke.min_m,
        geometry.main_stroke.max_m,
        geometry.sub_stroke.min_m,
        geometry.sub_stroke.max_m,
        1.0 if elastic else 0.0,
    ]
    return np.asarray(GeometryParams.values(geometry) + BodyParams.values(model) + scal)


def node_times(layout: _Layout, seat_off: float) -> FloatArray:
    """Normalised times of the nodes for a seat-off fraction."""
    t1 = seat_off * np.arange(layout.n1 + 1) / layout.n1
    t2 = seat_off + (1 - seat_off) * np.arange(1, layout.n2 + 1) / layout.n2
    return np.concatenate((t1, t2))


def _guess_angles(tau: FloatArray, seated_thigh: float) -> FloatArray:
    """(3, n) warm-start angles (rad): the reference's shank and thigh and a trunk lean."""
    shank, thigh = reference_angles_deg(tau)
    thigh = thigh + (seated_thigh - 180.0) * (thigh - 90.0) / 90.0
    lean = np.sin(np.pi * np.clip(tau / (2 * _GUESS_SEAT_OFF), 0, 1)) ** 2
    trunk = SEATED_TRUNK_DEG - _GUESS_LEAN_DEG * lean * (tau <= 2 * _GUESS_SEAT_OFF)
    return np.radians(np.vstack((shank, thigh, trunk)))


def warm_start(body: BodyProfile, layout: _Layout, duration_s: float) -> FloatArray:
    """The fitted reference at the nodes (seat-off 35 %): angles, rates, accelerations, seat."""
    tau = node_times(layout, _GUESS_SEAT_OFF)
    thigh0 = seated_thigh_deg(body)
    d = 1e-4
    q = _guess_angles(tau, thigh0)
    qp = _guess_angles(np.clip(tau + d, 0, 1), thigh0)
    qm = _guess_angles(np.clip(tau - d, 0, 1), thigh0)
    span = (np.clip(tau + d, 0, 1) - np.clip(tau - d, 0, 1)) * duration_s
    v = (qp - qm) / span
    a = (qp - 2 * q + qm) / (d * duration_s) ** 2
    v[:, [0, -1]] = 0.0
    a[:, [0, -1]] = 0.0
    q[:, -1] = np.radians(STANDING_DEG)
    model = SegmentModel.for_body(body)
    n1 = layout.n1
    loads = inverse_dynamics(
        model,
        (q[0, : n1 + 1], q[1, : n1 + 1], q[2, : n1 + 1]),
        (v[0, : n1 + 1], v[1, : n1 + 1], v[2, : n1 + 1]),
        (a[0, : n1 + 1], a[1, : n1 + 1], a[2, : n1 + 1]),
        np.ones(n1 + 1),
    )
    return np.concatenate(
        (
            q.T.ravel(),
            v.T.ravel(),
            a.T.ravel(),
            loads.seat_force,
            [_GUESS_SEAT_OFF],
            np.zeros(len(FAMILIES)),
        )
    )


def _solve(
    nlp: _Nlp, x0: FloatArray, p: FloatArray, elastic: bool
) -> tuple[FloatArray, bool, str, int]:
    lo, hi = nlp.bounds(elastic)
    sol = nlp.solver(x0=np.clip(x0, lo, hi), p=p, lbx=lo, ubx=hi, lbg=nlp.lbg, ubg=nlp.ubg)
    stats = nlp.solver.stats()
    status = str(stats["return_status"])
    ok = status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    return np.asarray(sol["x"]).ravel(), ok, status, int(stats.get("iter_count", 0))


def sample(layout: _Layout, x: FloatArray, duration_s: float, period_s: float) -> JointTrajectory:
    """The collocation polynomials (q cubic in each interval) every control period."""
    q, v, a, s = layout.split_values(x)
    knots = node_times(layout, s) * duration_s
    n = max(2, math.ceil(duration_s / period_s - 1e-9))
    t = np.linspace(0.0, duration_s, n + 1)
    i = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 2)
    h = knots[i + 1] - knots[i]
    dt = t - knots[i]
    out = q[:, i] + v[:, i] * dt + a[:, i] * dt**2 / 2 + (a[:, i + 1] - a[:, i]) * dt**3 / (6 * h)
    return JointTrajectory(
        time_s=t, shank=out[0], thigh=out[1], trunk=out[2], source="robot-feasible optimum"
    )


def robot_optimum(
    body: BodyProfile,
    geometry: Geometry,
    load: SeatLoad,
    duration_s: float,
    limits: ActuatorLimits | None = None,
    settings: CollocationSettings | None = None,
    load_model: LoadModel = CALIBRATED,
    start: FloatArray | None = None,
) -> CollocationResult:
    """The user's optimum inside the robot's limits, or the binding family proved by relaxation.

    `start` replaces the fitted reference as the initial point (a neighbour's `solution`).
    """
    started = time.perf_counter()
    limits = limits or ActuatorLimits()
    settings = settings or CollocationSettings()
    nlp = _nlp(limits, settings, load_model)
    lay = nlp.layout
    x0 = warm_start(body, lay, duration_s) if start is None else start
    p = parameters(body, geometry, load, duration_s, elastic=False)
    x, ok, status, iters = _solve(nlp, x0, p, elastic=False)
    outcome, binding, slacks, detail = Outcome.RUN, None, {}, "run inside every limit"
    if not ok:
        pe = parameters(body, geometry, load, duration_s, elastic=True)
        xe, ok_e, status_e, it_e = _solve(nlp, x0, pe, elastic=True)
        iters += it_e
        slack = xe[-len(FAMILIES) :]
        slacks = {str(f): float(s) for f, s in zip(FAMILIES, slack, strict=True)}
        over = [
            (float(s), f)
            for s, f in zip(slack, FAMILIES, strict=True)
            if s > settings.slack_tolerance
        ]
        if ok_e and over:
            outcome, x, status = Outcome.INFEASIBLE, xe, status_e
            size, binding = max(over)
            unit = SLACK_UNITS[binding][1]
            detail = f"no run exists: {binding} short by {size:.3g} {unit} at best (relaxation)"
        elif ok_e:
            x2, ok2, status2, it2 = _solve(nlp, xe, p, elastic=False)
            iters += it2
            if ok2:
                x, status = x2, status2
            else:
                outcome, x, status = Outcome.RUN_AT_LIMITS, xe, status_e
                detail = "run inside the limits but not their planning reserves (relaxation)"
        else:
            outcome, status = Outcome.NOT_CONVERGED, status
            detail = f"IPOPT: {status}; relaxation: {status_e}"
    trajectory = sample(lay, x, duration_s, limits.control_period_s)
    s = float(x[9 * lay.nodes + lay.n1 + 1])
    report = CollocationReport(
        outcome=outcome,
        binding=binding,
        slacks=slacks,
        detail=detail,
        cost=float(nlp.cost_fn(x, p)),
        seat_off_s=s * duration_s,
        duration_s=duration_s,
        iterations=iters,
        solver_status=status,
        elapsed_s=time.perf_counter() - started,
    )
    return CollocationResult(trajectory=trajectory, report=report, solution=x)
