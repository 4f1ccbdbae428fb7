"""The robot's and the body's equations as CasADi expressions, for the collocation NLP.

One symbolic copy of the equations that numpy evaluates elsewhere: the forward map of
device.model.kinematics (knee, hip, slider, L_M, α_i, L_S and the knee angle behind the
singularity margin), the seat link's statics of device.motion.statics (main thrust, guide
load, sub force) and the three-segment inverse dynamics of device.person.sts_model, with the
seat force as a decision variable instead of the closed-form best support. Each function takes
CasADi SX (or MX) values and the per-person parameters as SX symbols, so one NLP is built once
and solved for everyone; tests/device/person/test_symbolic.py checks every output against the
numpy forms.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import casadi as ca

from device.model.geometry import Geometry
from device.person.sts_model import GRAVITY, SegmentModel

Sym = ca.SX


@dataclass(frozen=True)
class GeometryParams:
    """The geometry fields the forward map reads, as symbols (or numbers for a numeric call)."""

    ankle_x: Sym
    ankle_y: Sym
    shank_link: Sym
    thigh_length: Sym
    slider_along: Sym
    slider_below: Sym
    pivot_x: Sym
    pivot_y: Sym
    arm_x: Sym
    arm_y: Sym
    offset: Sym

    @staticmethod
    def values(g: Geometry) -> list[float]:
        """The numbers of a Geometry in field order (the NLP's parameter slice)."""
        return [
            g.ankle_x_m,
            g.ankle_y_m,
            g.shank_link_m,
            g.thigh_length_m,
            g.slider_along_thigh_m,
            g.slider_below_thigh_m,
            g.pivot_x_m,
            g.pivot_y_m,
            g.arm_x_m,
            g.arm_y_m,
            g.offset_rad,
        ]


@dataclass(frozen=True)
class BodyParams:
    """The SegmentModel fields inverse dynamics reads, as symbols."""

    body_mass_kg: Sym
    shank_m: Sym
    thigh_m: Sym
    shank_mass: Sym
    thigh_mass: Sym
    hat_mass: Sym
    shank_com_from_ankle: Sym
    thigh_com_from_knee: Sym
    hat_com_from_hip: Sym
    shank_inertia: Sym
    thigh_inertia: Sym
    hat_inertia: Sym
    heel_x: Sym
    toe_x: Sym

    @staticmethod
    def values(m: SegmentModel) -> list[float]:
        """The numbers of a SegmentModel in field order."""
        return [float(getattr(m, f.name)) for f in fields(BodyParams)]


def symbols(cls: type[GeometryParams] | type[BodyParams], prefix: str) -> tuple[Sym, ...]:
    """One scalar SX symbol per field of a parameter record, in field order."""
    return tuple(Sym.sym(f"{prefix}_{f.name}") for f in fields(cls))


@dataclass(frozen=True)
class SymState:
    """The forward map's outputs at one posture (scalars)."""

    knee_x: Sym
    knee_y: Sym
    hip_x: Sym
    hip_y: Sym
    slider_x: Sym
    slider_y: Sym
    main_length: Sym
    main_angle: Sym
    sub_length: Sym
    knee_turn: Sym  # x = α_k − α_a + θ; the margin is min(x, π − x) on the working branch
    sub_signed: Sym  # 2 L_L sin((α_i − α_0)/2): L_S on the working branch α_i ≥ α_0, < 0 beyond


def forward(shank: Sym, thigh: Sym, g: GeometryParams) -> SymState:
    """device.model.kinematics.forward for one posture (docs/kinematics.md's equations)."""
    ca_, sa = ca.cos(shank), ca.sin(shank)
    ck, sk = ca.cos(thigh), ca.sin(thigh)
    kx = g.ankle_x + g.shank_link * ca_
    ky = g.ankle_y + g.shank_link * sa
    sx = kx + g.slider_along * ck - g.slider_below * sk
    sy = ky + g.slider_along * sk + g.slider_below * ck
    dx, dy = sx - g.pivot_x, sy - g.pivot_y
    lm = ca.sqrt(dx * dx + dy * dy)
    arm = ca.sqrt(g.arm_x * g.arm_x + g.arm_y * g.arm_y)
    tx = arm * dx / lm - g.arm_x
    ty = g.arm_y - arm * dy / lm
    return SymState(
        knee_x=kx,
        knee_y=ky,
        hip_x=kx + g.thigh_length * ck,
        hip_y=ky + g.thigh_length * sk,
        slider_x=sx,
        slider_y=sy,
        main_length=lm,
        main_angle=ca.atan2(dy, dx),
        sub_length=ca.sqrt(tx * tx + ty * ty),
        knee_turn=thigh - shank + g.offset,
        sub_signed=2.0 * arm * ca.sin((ca.atan2(dy, dx) - ca.atan2(g.arm_y, g.arm_x)) / 2.0),
    )


def seat_statics(
    s: SymState, g: GeometryParams, payload_n: Sym, seat_n: Sym, seat_com_fraction: Sym
) -> tuple[Sym, Sym]:
    """(main force per actuator, sub force) in N: the seat link of device.motion.statics.

    Unknowns [F_D, F_M, F_T] (shank link, main axial, main transverse) from ΣFx, ΣFy and the
    moments about the knee, solved by Cramer's rule; the sub force is F_T L_M over the arm's
    lever L_L cos((α_i − α_0)/2).
    """
    ux, uy = (s.knee_x - g.ankle_x) / g.shank_link, (s.knee_y - g.ankle_y) / g.shank_link
    ex, ey = (s.slider_x - g.pivot_x) / s.main_length, (s.slider_y - g.pivot_y) / s.main_length
    nx, ny = -ey, ex
    rx, ry = s.slider_x - s.knee_x, s.slider_y - s.knee_y
    seat_x = s.knee_x + seat_com_fraction * (s.hip_x - s.knee_x)
    a = ca.vertcat(
        ca.horzcat(ux, ex, nx),
        ca.horzcat(uy, ey, ny),
        ca.horzcat(0.0, rx * ey - ry * ex, rx * ny - ry * nx),
    )
    b = ca.vertcat(
        0.0,
        payload_n + seat_n,
        payload_n * (s.hip_x - s.knee_x) + seat_n * (seat_x - s.knee_x),
    )
    det = ca.det(a)

    def column(i: int) -> Sym:
        m = ca.horzcat(*[b if j == i else a[:, j] for j in range(3)])
        return ca.det(m) / det

    f_m, f_t = column(1), column(2)
    arm = ca.sqrt(g.arm_x * g.arm_x + g.arm_y * g.arm_y)
    lever = arm * ca.cos((s.main_angle - ca.atan2(g.arm_y, g.arm_x)) / 2.0)
    return f_m / 2.0, f_t * s.main_length / lever


@dataclass(frozen=True)
class SymLoads:
    """Inverse dynamics at one instant: moments (N·m), ground reaction (N) and CoM x (m)."""

    ankle_moment: Sym  # plantarflexion positive
    knee_moment: Sym  # extension positive
    hip_moment: Sym
    ground_x: Sym
    ground_y: Sym
    com_x: Sym


def inverse_dynamics(
    m: BodyParams,
    q: tuple[Sym, Sym, Sym],
    w: tuple[Sym, Sym, Sym],
    e: tuple[Sym, Sym, Sym],
    seat: Sym,
) -> SymLoads:
    """device.person.sts_model.inverse_dynamics with the seat's vertical force `seat` given."""
    ca_, sa = ca.cos(q[0]), ca.sin(q[0])
    ck, sk = ca.cos(q[1]), ca.sin(q[1])
    ct, st = ca.cos(q[2]), ca.sin(q[2])
    kx, ky = m.shank_m * ca_, m.shank_m * sa
    hx, hy = kx + m.thigh_m * ck, ky + m.thigh_m * sk

    def acc(length: Sym, c: Sym, s: Sym, wi: Sym, ei: Sym) -> tuple[Sym, Sym]:
        return length * (-ei * s - wi * wi * c), length * (ei * c - wi * wi * s)

    aka = acc(m.shank_m, ca_, sa, w[0], e[0])
    ahk = acc(m.thigh_m, ck, sk, w[1], e[1])
    csx, csy = m.shank_com_from_ankle * ca_, m.shank_com_from_ankle * sa
    acs = acc(m.shank_com_from_ankle, ca_, sa, w[0], e[0])
    ctx, cty = kx + m.thigh_com_from_knee * ck, ky + m.thigh_com_from_knee * sk
    act = acc(m.thigh_com_from_knee, ck, sk, w[1], e[1])
    actx, acty = aka[0] + act[0], aka[1] + act[1]
    chx, chy = hx + m.hat_com_from_hip * ct, hy + m.hat_com_from_hip * st
    ach = acc(m.hat_com_from_hip, ct, st, w[2], e[2])
    achx, achy = aka[0] + ahk[0] + ach[0], aka[1] + ahk[1] + ach[1]

    def moment(
        jx: Sym | float, jy: Sym | float, cx: Sym, cy: Sym, mass: Sym, ax: Sym, ay: Sym
    ) -> Sym:
        return mass * ((cx - jx) * (ay + GRAVITY) - (cy - jy) * ax)

    hat_k = moment(kx, ky, chx, chy, m.hat_mass, achx, achy) + m.hat_inertia * e[2]
    thigh_k = moment(kx, ky, ctx, cty, m.thigh_mass, actx, acty) + m.thigh_inertia * e[1]
    tau_hip = moment(hx, hy, chx, chy, m.hat_mass, achx, achy) + m.hat_inertia * e[2]
    tau_knee = hat_k + thigh_k - (hx - kx) * seat
    tau_ankle = (
        moment(0.0, 0.0, chx, chy, m.hat_mass, achx, achy)
        + m.hat_inertia * e[2]
        + moment(0.0, 0.0, ctx, cty, m.thigh_mass, actx, acty)
        + m.thigh_inertia * e[1]
        + moment(0.0, 0.0, csx, csy, m.shank_mass, acs[0], acs[1])
        + m.shank_inertia * e[0]
        - hx * seat
    )
    total = m.shank_mass + m.thigh_mass + m.hat_mass
    fgx = m.shank_mass * acs[0] + m.thigh_mass * actx + m.hat_mass * achx
    fgy = (
        m.shank_mass * (acs[1] + GRAVITY)
        + m.thigh_mass * (acty + GRAVITY)
        + m.hat_mass * (achy + GRAVITY)
        - seat
    )
    com_x = (m.shank_mass * csx + m.thigh_mass * ctx + m.hat_mass * chx) / total
    return SymLoads(
        ankle_moment=tau_ankle,
        knee_moment=-tau_knee,
        hip_moment=tau_hip,
        ground_x=fgx,
        ground_y=fgy,
        com_x=com_x,
    )
