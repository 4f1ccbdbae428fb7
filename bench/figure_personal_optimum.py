"""Figure and table of docs/personalisation.md §4b: the fitted reference against the own optimum.

Run: `.venv/bin/python bench/figure_personal_optimum.py docs/images/personal-optimum.png`.
For the paper's design user (1.70 m, 65 kg) on the default robot: segment angles, actuator
lengths against their stroke windows and the calibrated load rates at speed 10, and a table of
the peak calibrated load rates at 0 / 10 / 20 kg on the seat and speeds 5 / 10 beside Fig. 13.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from device.model.limits import ActuatorLimits
from device.motion.load_model import load_rates
from device.motion.schedule import build_schedule
from device.motion.statics import SeatLoad
from device.motion.trajectory import JointTrajectory
from device.person.body import BodyProfile
from device.person.collocation import robot_optimum
from device.person.eligibility import fitted_reference
from device.person.fitting import fit

PAPER_SUB = {0.0: 40.0, 10.0: 60.0, 20.0: 80.0}


def main() -> None:
    """Write the figure to argv[1] and print the load-rate table."""
    out = Path(sys.argv[1])
    body = BodyProfile(height_m=1.70, mass_kg=65.0)
    g = fit(body).geometry
    limits = ActuatorLimits()
    reference = fitted_reference(body)
    print(
        f"{'payload kg':>10} {'speed':>5} {'movement':>10} {'main %':>7} {'sub %':>7} {'paper':>14}"
    )
    optima: dict[float, JointTrajectory] = {}
    for kg in (0.0, 10.0, 20.0):
        load = SeatLoad(payload_kg=kg, seat_mass_kg=5.0)
        res = robot_optimum(body, g, load, reference.duration_s, limits)
        optima[kg] = res.trajectory
        for speed in (5, 10):
            for name, traj in (("reference", reference), ("optimum", res.trajectory)):
                r = load_rates(build_schedule(traj, g, limits, speed), g, load, limits)
                print(
                    f"{kg:>10.0f} {speed:>5} {name:>10} {100 * r.peak_main:>7.1f} "
                    f"{100 * r.peak_sub:>7.1f}   main 80, sub {PAPER_SUB[kg]:.0f}"
                )
    fig, axes = plt.subplots(1, 4, figsize=(19, 4.6), constrained_layout=True)
    load = SeatLoad(payload_kg=10.0, seat_mass_kg=5.0)
    for name, traj, style in (
        ("fitted reference", reference, "--"),
        ("own optimum", optima[10.0], "-"),
    ):
        sch = build_schedule(traj, g, limits, 10)
        t = sch.time_s
        ax = axes[0]
        ax.plot(traj.time_s, np.degrees(traj.shank), style, color="#1c7ed6", label=f"shank, {name}")
        ax.plot(traj.time_s, np.degrees(traj.thigh), style, color="#c92a2a", label=f"thigh, {name}")
        if traj.trunk is not None:
            ax.plot(
                traj.time_s, np.degrees(traj.trunk), style, color="#2b8a3e", label=f"trunk, {name}"
            )
        axes[1].plot(t, sch.targets.main_length * 1000, style, color="#7b2d8e", label=name)
        axes[2].plot(t, sch.targets.sub_length * 1000, style, color="#1c7ed6", label=name)
        r = load_rates(sch, g, load, limits)
        axes[3].plot(t, 100 * r.main_rate, style, color="#7b2d8e", label=f"main, {name}")
        axes[3].plot(t, 100 * r.sub_rate, style, color="#1c7ed6", label=f"sub, {name}")
    axes[0].set(title="segment angles (1.70 m, 65 kg)", xlabel="time (s)", ylabel="angle (°)")
    for ax, window, title in (
        (axes[1], g.main_stroke, "main actuator length"),
        (axes[2], g.sub_stroke, "sub-actuator length"),
    ):
        ax.axhline(window.min_m * 1000, color="k", lw=0.8, ls=":", label="stroke window")
        ax.axhline(window.max_m * 1000, color="k", lw=0.8, ls=":")
        ax.set(title=title, xlabel="time (s)", ylabel="length (mm)")
    axes[2].set_ylim(0, 60)
    axes[3].axhline(100, color="k", lw=0.8, ls=":", label="100 %")
    axes[3].set(
        title="calibrated load rate, 10 kg on the seat, speed 10",
        xlabel="time (s)",
        ylabel="load rate (%)",
        ylim=(0, 110),
    )
    for ax in axes:
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
