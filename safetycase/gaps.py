"""The completeness check of the safety case: every gap as a row (kind, item to jump to, message).

A gap is a hazard without controls, a control without passing evidence on the running version,
evidence that fails or is stale, an evidence link to nothing, an ALARP residual without
rationale, an intolerable residual, a hazard whose current revision is not signed accepted,
or a hazard whose fault tree (the register's, or a manifest's: safetycase/analyses.py) has a
single point of failure that no safety function covers.
"""

from __future__ import annotations

from collections.abc import Collection, Sequence
from enum import StrEnum
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict

from device.software_identity import identity_diff
from hazards.hazard import Control, ControlStep, Hazard, assess, control_number
from hazards.method import RiskMethod
from safetycase.evidence import (
    Evidence,
    Result,
    running_version,
)
from safetycase.evidence_service import EvidenceService
from safetycase.gsn import current_acceptance, evidence_for_control

if TYPE_CHECKING:
    from hazards.suspect import Reliance
    from safetycase.analyses import SafetyAnalyses
    from safetycase.completeness import Matrix
    from safetycase.functional_safety.records import SfVerdict


class GapKind(StrEnum):
    """What is missing or wrong."""

    HAZARD_WITHOUT_CONTROLS = "hazard-without-controls"
    CONTROL_WITHOUT_EVIDENCE = "control-without-evidence"
    EVIDENCE_FAILING = "evidence-failing"
    EVIDENCE_STALE = "evidence-stale"
    EVIDENCE_OPEN = "evidence-open"
    BROKEN_LINK = "broken-link"
    ALARP_WITHOUT_RATIONALE = "alarp-without-rationale"
    INTOLERABLE_RESIDUAL = "intolerable-residual"
    UNSIGNED_ACCEPTANCE = "unsigned-acceptance"
    SINGLE_POINT_UNCOVERED = "single-point-uncovered"
    MATRIX_CELL_EMPTY = "matrix-cell-empty"
    PL_NOT_SHOWN = "pl-not-shown"
    MATRIX_CONTRADICTED = "matrix-contradicted"
    SUSPECT_EVIDENCE = "suspect-evidence"
    SUSPECT_SIGNATURE = "suspect-signature"
    INFORMATION_ONLY = "information-only"


class Gap(BaseModel):
    """One row: the kind, the item to jump to (hazard, `HZ-001/C-0002`, evidence id), a message."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: GapKind
    item: str
    hazard: str | None
    message: str


def find_gaps(
    hazards: Sequence[Hazard],
    method: RiskMethod,
    evidence: Sequence[Evidence],
    analyses: SafetyAnalyses | None = None,
) -> list[Gap]:
    """Every gap of the register and its evidence, hazard by hazard, then evidence by evidence,
    then the single points of failure of the analyses' fault trees."""
    rows: list[Gap] = []
    used: set[str] = set()  # evidence some hazard or control relies on
    for hazard in hazards:
        rows.extend(_hazard_gaps(hazard, method, evidence, used))
    known: dict[str, Hazard] = {h.id: h for h in hazards}
    for record in evidence:
        rows.extend(_link_gaps(record, known))
        gap = _record_gap(record, record.id in used)
        if gap is not None:
            rows.append(gap)
    if analyses is not None:
        rows.extend(single_point_gaps(analyses, known))
    return rows


def single_point_gaps(analyses: SafetyAnalyses, known: Collection[str]) -> list[Gap]:
    """Per hazard of a tree, each single point of failure no safety function covers; a tree
    that names a hazard the register lacks is a broken link."""
    rows: list[Gap] = []
    for linked in analyses.trees:
        for hid in linked.hazards:
            if hid not in known:
                rows.append(
                    _gap(
                        GapKind.BROKEN_LINK,
                        linked.tree.name,
                        None,
                        f"fault tree {linked.tree.name} stands for {hid}, "
                        "which is not in the register",
                    )
                )
    for point in analyses.single_points():
        if point.covered:
            continue
        linked = point.tree
        for hid in linked.hazards:
            if hid in known:
                rows.append(
                    _gap(
                        GapKind.SINGLE_POINT_UNCOVERED,
                        hid,
                        hid,
                        f"{hid}: {point.event.name} alone causes '{linked.analysis.top_event}' "
                        f"(tree {linked.tree.name}) and {point.reason()}",
                    )
                )
    return rows


def _gap(kind: GapKind, item: str, hazard: str | None, message: str) -> Gap:
    return Gap(kind=kind, item=item, hazard=hazard, message=message)


def _hazard_gaps(
    hazard: Hazard, method: RiskMethod, evidence: Sequence[Evidence], used: set[str]
) -> list[Gap]:
    """A hazard's gaps: no controls, each unsupported control, its residual, its acceptance.

    Adds the evidence its controls and the hazard itself rely on to `used`.
    """
    assessment = assess(hazard, method)
    final = assessment.residual or assessment.initial
    rows: list[Gap] = []
    if not hazard.controls:
        rows.append(
            _gap(
                GapKind.HAZARD_WITHOUT_CONTROLS,
                hazard.id,
                hazard.id,
                f"{hazard.id} has no risk control measure (R={final.risk})",
            )
        )
    information_only = all(c.step is ControlStep.INFORMATION for c in hazard.controls)
    if hazard.controls and information_only and not hazard.rationale.strip():
        rows.append(
            _gap(
                GapKind.INFORMATION_ONLY,
                hazard.id,
                hazard.id,
                f"{hazard.id}: its only controls are information for use; ISO 12100 puts "
                f"inherent design and safeguarding first: say in the rationale why they "
                f"are not practicable",
            )
        )
    for index, control in enumerate(hazard.controls, start=1):
        records = evidence_for_control(hazard, index, control, evidence)
        used.update(r.id for r in records)
        if not any(r.supports for r in records):
            rows.append(_control_gap(hazard, index, control, records))
    if final.band == "alarp" and not hazard.rationale.strip():
        rows.append(
            _gap(
                GapKind.ALARP_WITHOUT_RATIONALE,
                hazard.id,
                hazard.id,
                f"{hazard.id}: R={final.risk} is ALARP but has no ALARP rationale",
            )
        )
    if final.band == "intolerable":
        rows.append(
            _gap(
                GapKind.INTOLERABLE_RESIDUAL,
                hazard.id,
                hazard.id,
                f"{hazard.id}: R={final.risk} is intolerable: reduce it",
            )
        )
    if current_acceptance(hazard) is None:
        rows.append(
            _gap(
                GapKind.UNSIGNED_ACCEPTANCE,
                hazard.id,
                hazard.id,
                f"{hazard.id} revision {hazard.revision} is {hazard.status.value}: "
                f"no signed acceptance",
            )
        )
    used.update(e.id for e in evidence if hazard.id in e.hazards)
    return rows


def _control_gap(hazard: Hazard, index: int, control: Control, records: list[Evidence]) -> Gap:
    """A control without passing evidence: none at all, or what its records are instead."""
    ref = control.id
    how = (
        f"no evidence for {control.safety_function}"
        if control.safety_function
        else f"no evidence linked to {ref}"
    )
    if records:
        how = (
            "no passing evidence on this version ("
            + ", ".join(f"{r.id} {'stale' if r.stale else r.result.value}" for r in records)
            + ")"
        )
    return _gap(
        GapKind.CONTROL_WITHOUT_EVIDENCE, ref, hazard.id, f"{ref} ({control.step.value}): {how}"
    )


def _link_gaps(record: Evidence, known: dict[str, Hazard]) -> list[Gap]:
    """The record's links to controls and hazards that are not in the register."""
    rows: list[Gap] = []
    for ref in record.controls:
        owner = control_number(ref)
        hid = owner[0] if owner else ref
        if hid not in known or known[hid].control(ref) is None:
            rows.append(
                _gap(
                    GapKind.BROKEN_LINK,
                    record.id,
                    hid if hid in known else None,
                    f"{record.id} supports {ref}, which is not in the register",
                )
            )
    for hid in record.hazards:
        if hid not in known:
            rows.append(
                _gap(
                    GapKind.BROKEN_LINK,
                    record.id,
                    None,
                    f"{record.id} supports {hid}, which is not in the register",
                )
            )
    return rows


def _record_gap(record: Evidence, used: bool) -> Gap | None:
    """Failing evidence; stale or open evidence only when something relies on it."""
    if record.result is Result.FAIL:
        return _gap(
            GapKind.EVIDENCE_FAILING,
            record.id,
            None,
            f"{record.id} ({record.kind.value}) fails: {record.summary()}",
        )
    if not used:
        return None
    if record.stale:
        running = running_version()
        return _gap(
            GapKind.EVIDENCE_STALE,
            record.id,
            None,
            f"{record.id} ({record.kind.value}) is from {record.software_version}, the running "
            f"code is {running} ({identity_diff(record.software_version, running)}): "
            f"repeat it on this code",
        )
    if record.result is Result.OPEN:
        return _gap(
            GapKind.EVIDENCE_OPEN,
            record.id,
            None,
            f"{record.id} ({record.kind.value}) is under way: {record.summary()}",
        )
    return None


def matrix_gaps(matrix: Matrix) -> list[Gap]:
    """The completeness matrix's cells nobody considered, and rationales its hazards contradict."""
    rows = [
        _gap(
            GapKind.MATRIX_CELL_EMPTY,
            f"{c.category.value}/{c.phase.value}",
            None,
            f"no hazard and no 'not applicable' rationale for {c.category.value} hazards "
            f"in {c.phase.value}",
        )
        for c in matrix.gaps()
    ]
    for c in matrix.contradictions():
        assert c.rationale is not None
        rows.append(
            _gap(
                GapKind.MATRIX_CONTRADICTED,
                f"{c.category.value}/{c.phase.value}",
                c.hazards[0],
                f"{', '.join(c.hazards)} are {c.category.value} hazards in {c.phase.value}, "
                f"which a rationale calls not applicable: {c.rationale.text[:80]}",
            )
        )
    return rows


def pl_gaps(verdicts: Sequence[SfVerdict]) -> list[Gap]:
    """Per safety function whose PL ≥ PLr is not shown, one row with every problem."""
    return [
        _gap(GapKind.PL_NOT_SHOWN, v.id, None, f"{v.id}: " + "; ".join(v.problems))
        for v in verdicts
        if not v.meets
    ]


def suspect_gaps(relied: Reliance, evidence: Sequence[Evidence]) -> list[Gap]:
    """Signatures and evidence that relied on a control which changed after them: suspect
    until the hazard is signed again, or the record re-run or linked again."""
    rows: list[Gap] = []
    for signed, change in relied.suspect_signatures():
        rows.append(
            _gap(
                GapKind.SUSPECT_SIGNATURE,
                change.hazard,
                change.hazard,
                f"{change.hazard}: the {signed.meaning} of r{signed.revision} by {signed.signer} "
                f"relied on {change.control}, {_changed(change.what, change.revision)}: "
                f"review {change.hazard} again",
            )
        )
    for record in evidence:
        for ref in record.controls:
            linked = relied.suspect_link(record.id, ref)
            if linked is None:
                continue
            rows.append(
                _gap(
                    GapKind.SUSPECT_EVIDENCE,
                    record.id,
                    linked.hazard,
                    f"{record.id} supports {ref}, {_changed(linked.what, linked.revision)} "
                    f"after the record: re-run it, or link it again "
                    f"(`riseguard evidence link {record.id} --control {ref}`)",
                )
            )
    return rows


def _changed(what: str, revision: int | None) -> str:
    at = f" in r{revision}" if revision is not None else ""
    return f"which was removed{at}" if what == "removed" else f"whose {what} changed{at}"


def compute_gaps(service: EvidenceService, analyses: SafetyAnalyses | None = None) -> list[Gap]:
    """The gaps of an open register and its evidence, on the running version, each single
    point of failure of the analyses' trees no safety function covers (the register's own
    analyses unless others are given), what relied on a control that changed since, and each
    safety function whose PL ≥ PLr is not shown."""
    from safetycase.analyses import register_analyses
    from safetycase.sf_service import SafetyFunctionService

    register = service.register
    if analyses is None:
        analyses = register_analyses(service)
    evidence = service.list_evidence()
    rows = find_gaps(register.hazards(), register.method, evidence, analyses)
    rows.extend(suspect_gaps(register.reliance(), evidence))
    rows.extend(pl_gaps([v for _, v in SafetyFunctionService(service).verdicts()]))
    return rows
