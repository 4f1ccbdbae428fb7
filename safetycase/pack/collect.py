"""Collect the audit pack from an open register: read everything once, compute the case, the
gaps, the SF verdicts, the completeness matrix and the analyses, and lay them out as sheets.
"""

from __future__ import annotations

from pathlib import Path

from device.software_identity import running_identity
from hazards.anchor import HEAD_FILE, format_head
from hazards.audit import utc_now
from hazards.seed import EXAMPLE_NOTE
from hazards.service import RegisterService
from safetycase.completeness import Rationale, example_rationales, load_rationales
from safetycase.evidence_service import EvidenceService
from safetycase.gaps import find_gaps, pl_gaps, suspect_gaps
from safetycase.gsn import INTENDED_USE, build_safety_case
from safetycase.gsn_export import to_dot
from safetycase.pack import front, sheets
from safetycase.pack.analyses import fault_tree_sheet, fmea_sheet, pack_analyses, tree_dots
from safetycase.pack.fonts import FAMILY
from safetycase.pack.functional import completeness_sheet, sf_sheet
from safetycase.pack.gsn_modules import modules
from safetycase.pack.model import AuditPack, Figure, PackOptions
from safetycase.sf_service import SafetyFunctionService


def _baseline_line(register: RegisterService) -> str:
    """The newest baseline the pack is measured against, and how far the register moved."""
    baselines = register.baselines()
    if not baselines:
        return "none (freeze one with `riseguard baseline create NAME`)"
    newest = baselines[-1]
    moved = len(register.diff_baselines(newest.name))
    return (
        f"{newest.name} (event #{newest.seq}, sha256 {newest.content_hash}, "
        f"{newest.hazards} hazards); {moved} hazard(s) changed since"
    )


def _identity_line(running: str) -> str:
    """The running code's version and its full source digest (the stamp shows 8 characters)."""
    identity = running_identity()
    if running != identity.stamp:  # a service told to judge against another version
        return running
    return f"{identity.version}, sources SHA-256 {identity.sources}"


_CAPTIONS = {
    "gsn-top": "S1 is argued over one module per hazard goal (G-HZ-…) on the pages that "
    "follow; S2 over the safety functions' module after them.",
}


def _rationales(path: Path | None) -> list[Rationale]:
    return load_rationales(path) if path is not None else example_rationales()


def collect(
    service: EvidenceService,
    options: PackOptions | None = None,
    *,
    analyses: Path | None = None,
    rationales: Path | None = None,
    drawings: bool = True,
) -> AuditPack:
    """Read the register, its evidence, SF records and audit trail once, and lay out the pack.

    `analyses` is an analyses manifest and `rationales` a completeness rationales file (both
    default to the register's own analyses and the packaged example rationales); `drawings=False`
    skips the Graphviz figures."""
    options = options or PackOptions()
    register = service.register
    # first: the example register's analyses are seeded on first read (chain events), and the
    # head the pack names must be the one after them
    linked = pack_analyses(service, analyses)
    verdicts = SafetyFunctionService(service).verdicts()  # (its records are seeded likewise)
    hazards = register.hazards()
    method = register.method
    evidence = service.list_evidence()
    info = register.info()
    audit = service.verify()
    head = register.head()
    baseline = _baseline_line(register)
    functions = [v for _, v in verdicts]
    case = build_safety_case(hazards, method, evidence, service.running, functions, linked)
    gaps = tuple(
        find_gaps(hazards, method, evidence, linked)
        + suspect_gaps(register.reliance(), evidence)
        + pl_gaps(functions)
    )
    tables = [
        sheets.initial_sheet(hazards, method),
        sheets.residual_sheet(hazards, method),
        sheets.trace_sheet(hazards, evidence, case),
        sf_sheet(verdicts),
        completeness_sheet(hazards, _rationales(rationales)),
    ]
    if linked.fmea is not None:
        tables.append(fmea_sheet(linked.fmea, linked.fmea_source or "the register"))
    if linked.trees:
        tables.append(fault_tree_sheet(linked))
    tables += [
        sheets.signature_sheet(hazards),
        sheets.evidence_sheet(evidence, service.running),
        sheets.gap_sheet(gaps),
    ]
    now = utc_now()
    revision = options.revision or f"E{head[0]}"
    counts = case.counts()
    cover = (
        ("Document", "Audit pack: risk assessment sheets and safety case"),
        ("Document number", options.document_number),
        ("Revision", f"{revision} (made at audit event #{head[0]})"),
        ("Device", "Non-wearable sit-to-stand assistance robot (four-bar seat robot)"),
        ("Software version", service.running),
        ("Software identity", _identity_line(service.running)),
        ("Generated", f"{now[:19]}Z by {service.user}"),
        ("Register", front.register_label(register.url)),
        ("Risk method", f"{method.name} — R = {method.formula}"),
        ("Hazards", str(info.hazards)),
        ("Baseline", baseline),
        ("Audit chain", ("INTACT — " if audit.intact else "BROKEN — ") + audit.message),
        (
            "Audit head",
            f"{format_head(*head)} — keep it outside the register: "
            f"`riseguard audit verify --head SEQ:HASH`, or `--against` this pack ({HEAD_FILE})",
        ),
        (
            "Safety case",
            ("top goal SUPPORTED" if case.supported else "top goal NOT supported")
            + f" ({counts.get('supported', 0)} supported, {counts.get('unsupported', 0)} "
            f"unsupported, {counts.get('undeveloped', 0)} undeveloped elements)",
        ),
        ("Gaps", str(len(gaps))),
        ("Evidence records", str(len(evidence))),
    ) + ((("Note", EXAMPLE_NOTE),) if info.example else ())
    sign_off = front.sign_off(hazards, options, service.user, now[:10])
    sections = (
        front.sign_off_section(sign_off),
        front.bands_section(method, hazards),
        front.scales_section(method),
        front.scope_section(register, INTENDED_USE),
        front.standards_section(),
    )
    figures: list[Figure] = []
    if drawings:
        figures = [
            Figure(name, title, to_dot(m, "", FAMILY), _CAPTIONS.get(name, ""))
            for name, title, m in modules(case)
        ]
        figures += [Figure(name, title, dot) for name, title, dot in tree_dots(linked, FAMILY)]
    return AuditPack(
        generated_at=now,
        generated_by=service.user,
        software_version=service.running,
        register_url=front.register_label(register.url),
        document_number=options.document_number,
        revision=revision,
        method=method,
        example=info.example,
        audit=audit,
        head=head,
        baseline=baseline,
        hazards=tuple(hazards),
        case=case,
        gaps=gaps,
        cover=cover,
        sign_off=sign_off,
        front=sections,
        tables=tuple(tables),
        elements=sheets.gsn_sheet(case),
        figures=tuple(figures),
    )
