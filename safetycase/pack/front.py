"""The front matter an auditor files with a risk sheet: document control, the prepared /
reviewed / approved block, the method's scales and band thresholds, the bands before and after
measures, scope and limits of use, and the standards referenced.

Everything comes from data: the scales and bands from the register's risk method, the names
and dates from its users and signatures (or the exporter's options), the scope from the
register's own fields where it has them.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Sequence
from pathlib import PurePath
from typing import Any

from sqlalchemy.engine import make_url

from hazards.hazard import Hazard, assess
from hazards.method import RiskMethod
from safetycase.pack.model import Cell, PackOptions, Section, SignOff, Table

STANDARDS: tuple[tuple[str, str], ...] = (
    ("ISO 12100:2010", "Safety of machinery — risk assessment and risk reduction (method, §5–6)"),
    ("ISO 13482:2014", "Robots and robotic devices — safety requirements for personal care robots"),
    ("ISO 13849-1:2023", "Safety-related parts of control systems — PLr and PL achieved"),
    ("ISO 13849-2:2012", "Safety-related parts of control systems — validation"),
    ("IEC 60812:2018", "Failure modes and effects analysis (FMEA and FMECA)"),
    ("IEC 61025:2006", "Fault tree analysis (FTA)"),
    ("IEC 80601-2-78:2019", "Medical robots for rehabilitation — considered for classification"),
    ("GSN Community Standard v3", "Goal Structuring Notation of the safety case"),
)
"""What the pack's sheets apply or cite; the risk method's own source is on its line."""

NOT_RECORDED = "not recorded in the register"


def register_label(url: str) -> str:
    """The register without its local path or credentials: engine and database name only."""
    try:
        parsed = make_url(url)
    except Exception:  # a URL we cannot parse is named by its scheme alone
        return url.split(":", 1)[0] or "register"
    backend = parsed.get_backend_name()
    name = PurePath(parsed.database or "").name or "(in memory)"
    return f"{'SQLite file' if backend == 'sqlite' else backend + ' database'} {name}"


def _latest(hazards: Sequence[Hazard], meaning: str) -> tuple[str, str]:
    """Names of everyone who signed current revisions with `meaning`, and the latest date."""
    signed = [
        s
        for h in hazards
        for s in h.signatures
        if s.meaning == meaning and s.revision == h.revision
    ]
    names = ", ".join(sorted({s.signer for s in signed}))
    return names, max((s.at[:10] for s in signed), default="")


def sign_off(
    hazards: Sequence[Hazard], options: PackOptions, exporter: str, today: str
) -> tuple[SignOff, ...]:
    """Prepared / reviewed / approved: names from the options, else the exporting user and the
    signers of the current revisions' reviews and acceptances, with their latest dates."""
    reviewers, reviewed_at = _latest(hazards, "reviewed")
    approvers, approved_at = _latest(hazards, "accepted")
    return (
        SignOff("Prepared", options.prepared_by or exporter, today, "exported the pack"),
        SignOff(
            "Reviewed",
            options.reviewed_by or reviewers or "(no current review)",
            reviewed_at,
            "signed reviews of the current revisions",
        ),
        SignOff(
            "Approved",
            options.approved_by or approvers or "(no current acceptance)",
            approved_at,
            "signed acceptances of the current revisions",
        ),
    )


def sign_off_section(rows: Sequence[SignOff]) -> Section:
    """The sign-off block as a table with a column left for a handwritten signature."""
    return Section(
        name="Sign-off",
        title="Prepared / reviewed / approved",
        note="Names and dates from the register's Ed25519 signatures (signatures.json) unless "
        "set when exporting",
        table=Table(
            name="Sign-off",
            title="Sign-off",
            note="",
            headers=("Role", "Name(s)", "Date", "Basis", "Signature"),
            rows=tuple((r.role, r.names, r.date, r.basis, "") for r in rows),
            widths=(5, 14, 5, 14, 10),
        ),
    )


def scales_section(method: RiskMethod) -> Section:
    """Every scale of the method with each score and what it means."""
    rows: list[tuple[Cell, ...]] = [
        (f"{s.key} — {s.name}", level.score, level.label)
        for s in method.scales
        for level in s.levels
    ]
    return Section(
        name="Scales",
        title="Scale definitions of the risk method",
        note=f"{method.name}: R = {method.formula}. {method.description}",
        table=Table(
            name="Scales",
            title="Scales",
            note="",
            headers=("Scale", "Score", "Meaning"),
            rows=tuple(rows),
            widths=(14, 3, 30),
        ),
    )


def _band_range(method: RiskMethod, index: int) -> str:
    if method.matrix is not None:
        return "by the matrix of the method (cells below)"
    band = method.bands[index]
    top = max(method.evaluate_all())
    following = method.bands[index + 1].min_risk if index + 1 < len(method.bands) else None
    upper = (following - 1) if following is not None else top
    return f"{band.min_risk} ≤ R ≤ {upper}"


def bands_section(method: RiskMethod, hazards: Sequence[Hazard]) -> Section:
    """The band thresholds with what each requires, and how many hazards fall in each before
    and after measures (a hazard without a residual estimate is counted as 'not yet')."""
    initial = Counter(assess(h, method).initial.band for h in hazards)
    residual: Counter[str] = Counter()
    for h in hazards:
        score = assess(h, method).residual
        residual[score.band if score else "-"] += 1
    rows: list[tuple[Cell, ...]] = [
        (b.label, _band_range(method, i), b.requirement, initial[b.code], residual[b.code])
        for i, b in enumerate(method.bands)
    ]
    rows.append(("no residual estimate yet", "", "", "", residual["-"]))
    rows.append(("total", "", "", len(hazards), len(hazards)))
    matrix_note = ""
    if method.matrix is not None:
        rows_scale, cols_scale = method.scales
        lines = [
            f"{rows_scale.key}={score}: " + " ".join(method.band(code).label for code in row)
            for score, row in zip(
                sorted(rows_scale.scores, reverse=True), method.matrix, strict=True
            )
        ]
        matrix_note = f" Matrix ({rows_scale.key} rows × {cols_scale.key} ascending): " + "; ".join(
            lines
        )
    return Section(
        name="Bands",
        title="Risk bands: thresholds, requirements, and hazards before / after measures",
        note=f"Thresholds from the method {method.id}.{matrix_note}",
        table=Table(
            name="Bands",
            title="Bands",
            note="",
            headers=("Band", "Range of R", "Requires", "Before measures", "After measures"),
            rows=tuple(rows),
            band_column=0,
            band_codes=(*(b.code for b in method.bands), None, None),
            widths=(6, 7, 30, 5, 5),
        ),
    )


SCOPE_ITEMS: tuple[tuple[str, str], ...] = (
    ("intended_use", "Intended use"),
    ("foreseeable_misuse", "Reasonably foreseeable misuse"),
    ("use", "Use limits (ISO 12100 §5.3.2)"),
    ("space", "Space limits (§5.3.3)"),
    ("time", "Time limits (§5.3.4)"),
    ("classification", "Classification decision (ISO 13482 or IEC 80601-2-78)"),
)


def _register_limits(register: Any) -> dict[str, str]:
    """The register's ISO 12100 §5.3 items (`machine_limits()`, where the register service has
    it), by field name; empty for a register that keeps none."""
    reader = getattr(register, "machine_limits", None)
    if not callable(reader):
        return {}
    found = reader()
    data = found.model_dump() if hasattr(found, "model_dump") else dict(found)
    return {str(k): str(v) for k, v in data.items() if v is not None}


def scope_section(register: Any, intended_use: str) -> Section:
    """Scope and limits of use: each §5.3 item from the register, or a plain "not recorded"."""
    limits = _register_limits(register)
    lines = tuple(
        (label, limits.get(key, "").strip() or NOT_RECORDED) for key, label in SCOPE_ITEMS
    )
    return Section(
        name="Scope",
        title="Scope and limits of use",
        note="Intended use argued in the safety case (context C1): " + intended_use,
        lines=lines,
    )


def standards_section() -> Section:
    """The standards the pack applies or cites."""
    return Section(
        name="Standards",
        title="Standards referenced",
        lines=STANDARDS,
    )
