"""The register's sheets of the pack: the risk assessment before and after measures, the
control and verification trace, signatures, evidence and the safety case's gaps.

Bands are shown by the method's labels (`ALARP`, not the code `alarp`); the code of each row
is kept beside it for colouring. R is a column computed from the score columns, so the XLSX
writer can make it a formula of those cells.
"""

from __future__ import annotations

from collections.abc import Sequence

from hazards.hazard import Hazard, assess
from hazards.method import RiskMethod
from safetycase.evidence import Evidence
from safetycase.gaps import Gap
from safetycase.gsn import (
    SafetyCase,
    Support,
    control_goal_id,
    evidence_for_control,
    evidence_for_hazard,
)
from safetycase.pack.model import Cell, Table


def _label(method: RiskMethod, code: str | None) -> str | None:
    return method.band(code).label if code else None  # type: ignore[arg-type]


def initial_sheet(hazards: Sequence[Hazard], method: RiskMethod) -> Table:
    """Risk assessment sheet before measures: hazard, situation, harm, scores, R, band."""
    keys = tuple(s.key for s in method.scales)
    rows: list[tuple[Cell, ...]] = []
    codes: list[str | None] = []
    for number, hazard in enumerate(hazards, start=1):
        score = assess(hazard, method).initial
        rows.append(
            (
                number,
                hazard.id,
                hazard.title,
                hazard.category.value,
                hazard.phase.value,
                hazard.situation,
                hazard.harm,
                ", ".join(p.value for p in hazard.persons),
                *(hazard.initial.scores.get(k) for k in keys),
                score.risk,
                _label(method, score.band),
            )
        )
        codes.append(score.band)
    first = 8
    return Table(
        name="Initial analysis",
        title="Risk assessment sheet — initial analysis (before measures)",
        note=f"R = {method.formula} ({method.name}); scales and bands: see the cover",
        headers=(
            "No.",
            "ID",
            "Risk item",
            "Hazard type",
            "Phase",
            "Hazardous situation",
            "Harm",
            "Persons",
            *keys,
            "R",
            "Band",
        ),
        rows=tuple(rows),
        band_column=first + len(keys) + 1,
        band_codes=tuple(codes),
        id_columns=(1,),
        score_columns=tuple(range(first, first + len(keys))),
        risk_column=first + len(keys),
        anchor_column=1,
        widths=(2.5, 5, 14, 7, 6, 16, 12, 6, *(2.5 for _ in keys), 3, 6),
    )


def _measures(hazard: Hazard) -> str:
    return "; ".join(
        f"{c.id} [{c.step.value}] {c.description}"
        + (f" ({c.safety_function})" if c.safety_function else "")
        for c in hazard.controls
    )


def residual_sheet(hazards: Sequence[Hazard], method: RiskMethod) -> Table:
    """Risk assessment sheet after measures: the controls, residual scores, R, band, rationale."""
    keys = tuple(s.key for s in method.scales)
    rows: list[tuple[Cell, ...]] = []
    codes: list[str | None] = []
    for number, hazard in enumerate(hazards, start=1):
        estimate = hazard.residual
        score = assess(hazard, method).residual
        rows.append(
            (
                number,
                hazard.id,
                hazard.title,
                _measures(hazard),
                *(estimate.scores.get(k) if estimate else None for k in keys),
                score.risk if score else None,
                _label(method, score.band if score else None),
                hazard.rationale,
                hazard.status.value,
                hazard.revision,
            )
        )
        codes.append(score.band if score else None)
    first = 4
    return Table(
        name="Re-analysis",
        title="Risk assessment sheet — re-analysis after measures (residual risk)",
        note="Measures in ISO 12100 three-step order; ALARP items carry a written rationale",
        headers=(
            "No.",
            "ID",
            "Risk item",
            "Measures",
            *keys,
            "R",
            "Band",
            "ALARP rationale",
            "Status",
            "Rev.",
        ),
        rows=tuple(rows),
        band_column=first + len(keys) + 1,
        band_codes=tuple(codes),
        id_columns=(1,),
        score_columns=tuple(range(first, first + len(keys))),
        risk_column=first + len(keys),
        widths=(2.5, 5, 11, 28, *(2.5 for _ in keys), 3, 6, 16, 5, 3),
    )


def _records(records: Sequence[Evidence]) -> str:
    return ", ".join(f"{r.id} ({'stale' if r.stale else r.result.value})" for r in records)


def trace_sheet(hazards: Sequence[Hazard], evidence: Sequence[Evidence], case: SafetyCase) -> Table:
    """Hazard → control → safety function → evidence, with the control goal's support."""
    rows: list[tuple[Cell, ...]] = []
    for hazard in hazards:
        for index, control in enumerate(hazard.controls, start=1):
            records = evidence_for_control(hazard, index, control, evidence)
            goal = case.node(control_goal_id(control))
            rows.append(
                (
                    control.id,
                    control.step.value,
                    control.description,
                    control.safety_function or "",
                    control.verification,
                    _records(records),
                    goal.support.value,
                )
            )
        for record in evidence_for_hazard(hazard, evidence):
            support = Support.SUPPORTED if record.supports else Support.UNSUPPORTED
            rows.append(
                (
                    hazard.id,
                    "hazard",
                    "(evidence linked to the hazard as a whole)",
                    "",
                    "",
                    _records([record]),
                    support.value,
                )
            )
    return Table(
        name="Control trace",
        title="Control and verification trace: hazard → control → safety function → evidence",
        note="A control is supported by passing evidence on the running version",
        headers=(
            "Control",
            "Step",
            "Measure",
            "Safety function",
            "Verification (register)",
            "Evidence",
            "Support",
        ),
        rows=tuple(rows),
        id_columns=(0, 3),
        widths=(6, 6, 22, 7, 18, 12, 6),
    )


def signature_sheet(hazards: Sequence[Hazard]) -> Table:
    """Who signed which revision with what meaning, and whether it is still current."""
    rows = tuple(
        (
            hazard.id,
            sig.signer,
            sig.at[:19],
            sig.meaning,
            sig.revision,
            "current"
            if sig.revision == hazard.revision
            else f"superseded (now r{hazard.revision})",
            sig.comment,
            sig.digest[:12],
        )
        for hazard in hazards
        for sig in hazard.signatures
    )
    return Table(
        name="Signatures",
        title="Signatures: who signed which revision, with what meaning",
        note="A signature binds to the revision's content digest; nobody signs their own change; "
        "signatures.json beside this file carries them for any Ed25519 tool",
        headers=(
            "Hazard",
            "Signer",
            "At (UTC)",
            "Meaning",
            "Revision",
            "Current?",
            "Comment",
            "Digest",
        ),
        rows=rows,
        id_columns=(0, 7),
        widths=(5, 6, 9, 7, 4, 9, 20, 7),
    )


def _evidence_row(e: Evidence) -> tuple[Cell, ...]:
    return (
        e.id,
        e.kind.value,
        e.title,
        e.result.value,
        "stale" if e.stale else "",
        e.software_version,
        e.config_hash,
        ", ".join((*e.safety_functions, *e.hazards, *e.controls)),
        e.summary(),
        e.recorded_by,
        e.recorded_at[:19],
    )


def evidence_sheet(evidence: Sequence[Evidence], running: str) -> Table:
    """Every evidence record, with its verdict, version and what it supports."""
    return Table(
        name="Evidence",
        title="Evidence list",
        note=f"Stale = recorded on another software version than {running}",
        headers=(
            "ID",
            "Kind",
            "Title",
            "Result",
            "Stale",
            "Version",
            "Config",
            "Supports",
            "Summary",
            "Recorded by",
            "Recorded at",
        ),
        rows=tuple(_evidence_row(e) for e in evidence),
        id_columns=(0,),
        anchor_column=0,
        widths=(5, 6, 12, 4, 4, 10, 7, 10, 16, 5, 8),
    )


def gap_sheet(gaps: Sequence[Gap]) -> Table:
    """The safety case's gaps: what is missing, where."""
    return Table(
        name="Gaps",
        title="Completeness check: gaps in the safety case",
        note=f"{len(gaps)} gap(s)",
        headers=("Kind", "Item", "Hazard", "Message"),
        rows=tuple((g.kind.value, g.item, g.hazard or "", g.message) for g in gaps),
        id_columns=(1, 2),
        widths=(8, 8, 5, 40),
    )


def gsn_sheet(case: SafetyCase) -> Table:
    """Every element of the safety case: id, type, support, text and links (the workbook's
    form of the argument; the drawings are in the PDF and in safety-case.svg)."""
    rows = tuple(
        (
            n.id,
            n.type.value,
            n.support.value,
            n.text,
            ", ".join(n.supported_by),
            ", ".join(n.in_context_of),
        )
        for n in case.nodes
    )
    return Table(
        name="Safety case",
        title=f"Safety case (GSN) — riseguard {case.software_version}",
        note="The argument element by element; drawn in the PDF (one module per hazard) and "
        "in safety-case.svg; safety-case.yaml renders with gsn2x",
        headers=("Element", "Type", "Support", "Text", "Supported by", "In context of"),
        rows=rows,
        id_columns=(0,),
        widths=(8, 5, 6, 40, 14, 8),
    )
