"""The SF sheet (per safety function: PLr, PL achieved, verdict, subsystems) and the ISO 12100
completeness matrix (hazard types × life-cycle phases) of the pack.

Both are computed by their owners (`sf_service`, `functional_safety`, `completeness`); this
module only lays them out as tables.
"""

from __future__ import annotations

from collections.abc import Sequence

from hazards.hazard import Hazard, LifecyclePhase
from safetycase.completeness import Matrix, Rationale, build_matrix
from safetycase.functional_safety.records import SfVerdict
from safetycase.functional_safety.subsystem import SubsystemResult
from safetycase.pack.model import Cell, Table
from safetycase.sf_service import StoredRecord


def _subsystem(r: SubsystemResult) -> str:
    a = r.assessment
    dc = f"{a.dcavg:.0%}" if a.dcavg is not None else "—"
    pl = a.pl.value if a.pl else "none"
    return (
        f"{r.name}: Cat. {a.category.value}, MTTFd {a.mttfd.years:.0f} y ({a.mttfd.band.value}), "
        f"DCavg {dc} ({a.dc_band.value}), CCF {a.ccf if a.ccf is not None else '—'}, PL {pl}"
    )


def _verdict(v: SfVerdict) -> str:
    if v.meets:
        return "PL ≥ PLr"
    if v.result is not None and v.result.meets_plr is False:
        return "PL < PLr"
    return "no verdict"


def sf_sheet(verdicts: Sequence[tuple[StoredRecord, SfVerdict]]) -> Table:
    """One row per safety function: requirement, PLr and what set it, PL, verdict, subsystems."""
    rows: list[tuple[Cell, ...]] = []
    codes: list[str | None] = []
    for stored, v in verdicts:
        record = stored.record
        plr = v.plr.plr.value if v.plr else "—"
        governed = ", ".join(v.plr.governed_by) if v.plr else ""
        pl = v.result.pl.value if v.result and v.result.pl else "—"
        response = f"{record.response_time_ms:g} ms" if record.response_time_ms else "—"
        subsystems = "; ".join(_subsystem(r) for r in v.result.subsystems) if v.result else ""
        rows.append(
            (
                record.id,
                record.name,
                record.safe_state,
                response,
                plr,
                governed,
                pl,
                _verdict(v),
                subsystems,
                "; ".join(v.problems),
                stored.revision,
            )
        )
        codes.append("low" if v.meets else "intolerable" if v.result else "alarp")
    return Table(
        name="Safety functions",
        title="Safety functions (ISO 13849-1): PLr, PL achieved and verdict per function",
        note="PLr from the risk graph over the hazards whose controls name the function (or "
        "entered with a rationale); PL by the simplified method, subsystems in series by "
        "Table 11. Records marked EXAMPLE in a seeded register are to be reviewed.",
        headers=(
            "SF",
            "Name",
            "Safe state",
            "Response",
            "PLr",
            "PLr set by",
            "PL",
            "Verdict",
            "Subsystems (category, MTTFd, DCavg, CCF, PL)",
            "Problems",
            "Rev.",
        ),
        rows=tuple(rows),
        band_column=7,
        band_codes=tuple(codes),
        id_columns=(0,),
        anchor_column=0,
        widths=(7, 9, 11, 6.5, 3, 6, 3, 5, 26.5, 19, 3),
    )


def _cell_text(hazards: tuple[str, ...], rationale: Rationale | None) -> tuple[str, str]:
    """What a matrix cell shows, and its state (hazards / n/a / contradicted / gap)."""
    if hazards and rationale is not None:
        return ", ".join(hazards) + " (marked n/a!)", "contradicted"
    if hazards:
        return ", ".join(hazards), "hazards"
    if rationale is not None:
        return "n/a", "n/a"
    return "GAP", "gap"


def completeness_sheet(hazards: Sequence[Hazard], rationales: Sequence[Rationale]) -> Table:
    """ISO 12100 Annex B hazard types (and ISO 13482 groups) × life-cycle phases; a cell with
    neither hazards nor a rationale is a gap. The rationales are listed under the matrix."""
    matrix: Matrix = build_matrix(hazards, rationales)
    phases = list(LifecyclePhase)
    rows: list[tuple[Cell, ...]] = []
    categories = list(dict.fromkeys(c.category for c in matrix.cells))
    for category in categories:
        cells = [matrix.cell(category, p) for p in phases]
        rows.append((category.value, *(_cell_text(c.hazards, c.rationale)[0] for c in cells)))
    gaps, contradictions = len(matrix.gaps()), len(matrix.contradictions())
    used = sorted({(r.category, r.phase, r.text) for r in rationales})
    notes = "; ".join(f"n/a [{c} × {p}]: {t}" for c, p, t in used)
    return Table(
        name="Completeness",
        title="Completeness matrix (ISO 12100 Annex B hazard types × life-cycle phases)",
        note=f"{gaps} gap(s), {contradictions} contradiction(s). Each cell holds hazards or a "
        f"recorded 'considered, not applicable' rationale; GAP: nobody has considered it. " + notes,
        headers=("Hazard type", *(p.value for p in phases)),
        rows=tuple(rows),
        widths=(7, *(5 for _ in phases)),
    )
