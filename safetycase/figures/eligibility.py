"""Figures of an eligibility run: outcome by height, and stroke use against the stroke windows.

Left: people per height bin, stacked by outcome (served or the first limit crossed). Middle and
right: each person's main and sub-actuator shortest and longest length against the installed
stroke window, showing which end of which window short or tall users run into (Agg backend).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.figure import Figure

from device.files.atomic_write import write_atomically
from device.model.geometry import Geometry
from device.person.eligibility import EligibilityResult, Limit

OUTCOME_COLOURS: dict[str, str] = {
    "served": "#2b8a3e",
    Limit.D_RANGE.value: "#868e96",
    Limit.SPACER_RANGE.value: "#adb5bd",
    Limit.THIGH.value: "#495057",
    Limit.MAIN_STROKE.value: "#7b2d8e",
    Limit.SUB_STROKE.value: "#1c7ed6",
    Limit.SPEED.value: "#f08c00",
    Limit.SINGULARITY.value: "#e8590c",
    Limit.THRUST.value: "#c92a2a",
    Limit.BALANCE.value: "#5c940d",
}
"""A colour per outcome: every Limit has one (a test checks), so no person drops off a plot."""


def _outcome(r: EligibilityResult) -> str:
    return "served" if r.first_limit is None else r.first_limit.value


def eligibility_figure(
    results: Sequence[EligibilityResult], geometry: Geometry | None = None, title: str = ""
) -> Figure:
    """The two-panel eligibility figure (outcome per height bin; stroke ranges vs windows)."""
    g = geometry or Geometry()
    heights = np.array([r.height_m * 100.0 for r in results])
    outcomes = [_outcome(r) for r in results]
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(17, 5.2), constrained_layout=True)
    uniq = np.unique(heights)
    if len(uniq) <= 200:  # a sweep: one bar per height
        width = float(np.min(np.diff(uniq))) if len(uniq) > 1 else 1.0
        edges = np.append(uniq - width / 2, uniq[-1] + width / 2)
    else:
        lo, hi = float(np.floor(heights.min())), float(np.ceil(heights.max()))
        width = max(1.0, (hi - lo) / 40.0)
        edges = np.arange(lo, hi + width + 1e-9, width)
    bottom = np.zeros(len(edges) - 1)
    for name, colour in OUTCOME_COLOURS.items():
        sel = np.array([o == name for o in outcomes])
        if not sel.any():
            continue
        counts, _ = np.histogram(heights[sel], bins=edges)
        ax1.bar(
            edges[:-1],
            counts,
            width=width,
            bottom=bottom,
            align="edge",
            color=colour,
            label=f"{name} ({int(sel.sum())})",
            edgecolor="white",
            linewidth=0.3,
        )
        bottom += counts
    for x in (140, 190):
        ax1.axvline(
            x, color="black", ls="--", lw=1, label="design range 140–190 cm" if x == 140 else None
        )
    ax1.set_xlabel("height (cm)")
    ax1.set_ylabel("people")
    ax1.set_title("Outcome by height (first limit crossed)")
    ax1.legend(fontsize=8, loc="upper left")
    order = np.argsort(heights)
    h = heights[order]
    for ax, axis, window, colours in (
        (ax2, "main", g.main_stroke, ("#7b2d8e", "#b197fc")),
        (ax3, "sub", g.sub_stroke, ("#1c7ed6", "#74c0fc")),
    ):
        ranges = (
            np.array(
                [r.main_length_range_m if axis == "main" else r.sub_length_range_m for r in results]
            )[order]
            * 1000.0
        )
        ax.scatter(h, ranges[:, 1], s=4, color=colours[1], label=f"{axis} longest")
        ax.scatter(h, ranges[:, 0], s=4, color=colours[0], label=f"{axis} shortest")
        ax.axhspan(
            window.min_m * 1000,
            window.max_m * 1000,
            color="#e9ecef",
            zorder=0,
            label=f"stroke window {window.min_m * 1000:.0f}–{window.max_m * 1000:.0f} mm",
        )
        ax.set_xlabel("height (cm)")
        ax.set_ylabel(f"{axis} actuator length (mm)")
        ax.set_title(f"{axis.capitalize()} actuator travel per person")
        ax.legend(fontsize=8, markerscale=3, loc="best")
    if title:
        fig.suptitle(title)
    return fig


def write_eligibility_figure(
    results: Sequence[EligibilityResult],
    path: Path,
    geometry: Geometry | None = None,
    title: str = "",
) -> None:
    """Write the eligibility figure as PNG, whole or not at all."""
    fig = eligibility_figure(results, geometry, title)
    try:
        write_atomically(Path(path), lambda tmp: fig.savefig(tmp, format="png", dpi=110))
    finally:
        plt.close(fig)
