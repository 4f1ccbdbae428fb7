"""The safety analyses the case cites: an FMEA worksheet and fault trees linked to hazards.

A manifest (TOML) names the worksheet and, per fault tree, its file, its top gate (optional)
and the hazards its top event stands for:

    fmea = "drive-chain.csv"
    [[tree]]
    file = "seat-drops.xml"
    hazards = ["HZ-002", "HZ-004", "HZ-011"]

Paths are relative to the manifest. The register holds its own analyses too, under the audit
chain: its FMEA (safetycase/fmea/store.py) and its trees with their top gate and hazards (the
manifest's entries, safetycase/fta/store.py); `load_register_analyses(session)` reads them
and is what the safety case, the TUI and the audit pack use unless a manifest is named. The
example register is seeded with the EXAMPLE set (`example_analyses()`), as chain events. A
single point of failure of a top event (a minimal cut set of one basic event) is covered when
the event cites an FMEA failure mode that a safety function detects; otherwise the hazards of
that tree get a gap in the safety case.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

from safetycase.errors import SafetyCaseError
from safetycase.fmea.example import example_worksheet
from safetycase.fmea.method import builtin_method
from safetycase.fmea.sheets import read_worksheet
from safetycase.fmea.worksheet import FailureMode, Worksheet
from safetycase.fta.analysis import Analysis, analyse
from safetycase.fta.mef import parse_mef, read_mef
from safetycase.fta.model import BasicEvent, FaultTree

if TYPE_CHECKING:
    from sqlalchemy.orm import Session

    from safetycase.evidence_service import EvidenceService

EXAMPLE_TREES: dict[str, tuple[str, ...]] = {
    "seat-drops.xml": ("HZ-002", "HZ-004", "HZ-011"),
    "seat-tilts.xml": ("HZ-001", "HZ-014"),
    "unexpected-motion.xml": ("HZ-010", "HZ-012"),
}
_HAZARD_ID = re.compile(r"[A-Z]+-[0-9]{3,}")


class AnalysesError(SafetyCaseError, ValueError):
    """A manifest, or a file it names, is not what was expected (one line: file and key)."""


@dataclass(frozen=True)
class LinkedTree:
    """A fault tree, its analysed top event and the hazards that top event stands for."""

    source: str
    tree: FaultTree
    analysis: Analysis
    hazards: tuple[str, ...]


@dataclass(frozen=True)
class SinglePoint:
    """A single point of failure of a tree, and what covers it (None: nothing does)."""

    tree: LinkedTree
    event: BasicEvent
    mode: FailureMode | None

    @property
    def covered(self) -> bool:
        """True when the event's FMEA failure mode is detected by a safety function."""
        return self.mode is not None and self.mode.safety_function is not None

    def reason(self) -> str:
        """Why it is not covered, for a gap's message."""
        if self.event.fmea_ref is None:
            return "cites no FMEA failure mode"
        if self.mode is None:
            return f"cites {self.event.fmea_ref}, which is not in the FMEA"
        return f"{self.mode.id} ({self.mode.item}) is detected by no safety function"


@dataclass(frozen=True)
class SafetyAnalyses:
    """The worksheet and the linked trees."""

    fmea: Worksheet | None
    trees: tuple[LinkedTree, ...]
    fmea_source: str | None = None  # the worksheet's file, when read from one
    fmea_revision: int | None = None  # the register's worksheet revision, when read from it
    tree_revisions: tuple[int, ...] = ()  # the register's revision of each tree, when read

    def single_points(self) -> list[SinglePoint]:
        """Every single point of failure of every tree, with the FMEA row it cites."""
        modes = {m.id: m for m in self.fmea.modes} if self.fmea else {}
        out = []
        for linked in self.trees:
            events = linked.tree.by_name
            for name in linked.analysis.single_points_of_failure:
                event = events[name]
                assert isinstance(event, BasicEvent)
                ref = event.fmea_ref
                out.append(SinglePoint(linked, event, modes.get(ref) if ref else None))
        return out


def check_hazard_ids(hazards: Any, where: str) -> tuple[str, ...]:
    """The hazard ids a tree stands for (AnalysesError unless a non-empty list of ids)."""
    ids = _hazards(list(hazards), where)
    if not ids:
        raise AnalysesError(f'{where}: hazards: expected at least one hazard id like "HZ-001"')
    return ids


def _hazards(value: Any, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(
        isinstance(h, str) and _HAZARD_ID.fullmatch(h) for h in value
    ):
        raise AnalysesError(f'{where}: hazards: expected a list of hazard ids like "HZ-001"')
    return tuple(value)


def _tree_entry(entry: Any, base: Path, where: str) -> LinkedTree:
    if not isinstance(entry, dict) or not isinstance(entry.get("file"), str):
        raise AnalysesError(f'{where}: expected a table with file = "TREE.xml"')
    unknown = set(entry) - {"file", "top", "hazards"}
    if unknown:
        raise AnalysesError(f"{where}: unknown key {sorted(unknown)[0]!r}")
    top = entry.get("top")
    if top is not None and not isinstance(top, str):
        raise AnalysesError(f"{where}: top: expected the name of a gate")
    hazards = _hazards(entry.get("hazards"), where)
    path = base / entry["file"]
    tree = read_mef([path])
    return LinkedTree(str(path), tree, analyse(tree, top), hazards)


def load_analyses(manifest: Path) -> SafetyAnalyses:
    """The analyses a manifest names (AnalysesError, MefError or FmeaError on bad input)."""
    try:
        data = tomllib.loads(manifest.read_text(encoding="utf-8"))
    except OSError as exc:
        raise AnalysesError(f"{manifest}: cannot be read: {exc.strerror}") from exc
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise AnalysesError(f"{manifest}: expected a TOML file: {exc}") from exc
    unknown = set(data) - {"fmea", "tree"}
    if unknown:
        raise AnalysesError(f"{manifest}: unknown key {sorted(unknown)[0]!r} (expected fmea, tree)")
    base = manifest.parent
    fmea = data.get("fmea")
    if fmea is not None and not isinstance(fmea, str):
        raise AnalysesError(f"{manifest}: fmea: expected the worksheet's file name")
    sheet = read_worksheet(base / fmea, builtin_method()) if fmea else None
    entries = data.get("tree", [])
    if not isinstance(entries, list):
        raise AnalysesError(f"{manifest}: tree: expected [[tree]] tables")
    trees = tuple(_tree_entry(e, base, f"{manifest}: tree[{i}]") for i, e in enumerate(entries))
    return SafetyAnalyses(sheet, trees, str(base / fmea) if fmea else None)


def write_back(analyses: SafetyAnalyses, manifest: Path) -> list[str]:
    """Write the worksheet and the trees over the files they were read from (each whole or not
    at all); the names written. Refused for analyses not read from `manifest`'s files."""
    from device.files.atomic_write import write_atomically
    from safetycase.fmea.sheets import worksheet_csv, worksheet_xlsx
    from safetycase.fta.mef import write_mef

    written = []
    if analyses.fmea is not None:
        if analyses.fmea_source is None:
            raise AnalysesError(f"{manifest}: the worksheet was not read from a file")
        target = Path(analyses.fmea_source)
        sheet = analyses.fmea
        data = worksheet_xlsx(sheet) if target.suffix.lower() == ".xlsx" else worksheet_csv(sheet)

        def write(tmp: Path) -> None:
            tmp.write_bytes(data)

        write_atomically(target, write)
        written.append(target.name)
    for linked in analyses.trees:
        if linked.source.startswith("(built-in"):
            raise AnalysesError(f"{manifest}: {linked.source} was not read from a file")
        write_mef(linked.tree, Path(linked.source))
        written.append(Path(linked.source).name)
    return written


def example_tree_xml(name: str) -> bytes:
    """The XML of one seeded example tree (a key of EXAMPLE_TREES)."""
    return resources.files("safetycase.fta").joinpath("examples", name).read_bytes()


def example_analyses() -> SafetyAnalyses:
    """The seeded analyses of the example register: its FMEA and three trees."""
    trees = []
    for name, hazards in EXAMPLE_TREES.items():
        tree = parse_mef(example_tree_xml(name), f"(built-in {name})")
        trees.append(LinkedTree(f"(built-in {name})", tree, analyse(tree), hazards))
    return SafetyAnalyses(example_worksheet(), tuple(trees))


def example_manifest() -> str:
    """The manifest text of the seeded set, as `riseguard fta example` writes it."""
    lines = ['fmea = "drive-chain.csv"', ""]
    for name, hazards in EXAMPLE_TREES.items():
        quoted = ", ".join(f'"{h}"' for h in hazards)
        lines += ["[[tree]]", f'file = "{name}"', f"hazards = [{quoted}]", ""]
    return "\n".join(lines)


REGISTER_SOURCE = "(register)"
ENV_ANALYSES = "RISEGUARD_ANALYSES"


def configured_analyses(evidence: EvidenceService) -> tuple[SafetyAnalyses, Path | None]:
    """The analyses of the manifest `RISEGUARD_ANALYSES` names (and its path), else the
    register's (and None): what the TUI shows and the safety case cites."""
    import os

    chosen = os.environ.get(ENV_ANALYSES)
    if chosen:
        path = Path(chosen).expanduser()
        return load_analyses(path), path
    return register_analyses(evidence), None


def load_register_analyses(session: Session) -> SafetyAnalyses:
    """The register's FMEA worksheet and fault trees as stored in this session (under the
    audit chain): what the safety case, the TUI and the audit pack show. No worksheet rows
    give `fmea=None`; the trees come in the order they were added."""
    import json

    from safetycase.fmea.store import read_sheet
    from safetycase.fta.store import stored_trees

    sheet = read_sheet(session)
    trees, revisions = [], []
    for row, tree in stored_trees(session):
        source = f"{REGISTER_SOURCE} {row.name}"
        hazards = tuple(json.loads(row.hazards))
        trees.append(LinkedTree(source, tree, analyse(tree, row.top), hazards))
        revisions.append(row.revision)
    worksheet = sheet.worksheet if sheet is not None and sheet.worksheet.modes else None
    return SafetyAnalyses(
        worksheet,
        tuple(trees),
        fmea_revision=sheet.revision if sheet is not None else None,
        tree_revisions=tuple(revisions),
    )


def register_analyses(evidence: EvidenceService) -> SafetyAnalyses:
    """The register's analyses, read as this user (the example set seeded first, once)."""
    evidence.register.whoami()
    seed_example_analyses(evidence)
    with evidence._read() as store:
        return load_register_analyses(store.session)


def seed_example_analyses(evidence: EvidenceService) -> bool:
    """Give the example register its EXAMPLE FMEA and fault trees, as chain events by the
    seed author, once (never again after they were deleted); whether anything was added."""
    from sqlalchemy import select

    from hazards.persistence import AuditRow
    from hazards.repository import Repository
    from safetycase.fmea.store import seed_example_fmea

    def seen(prefix: str) -> bool:
        query = select(AuditRow.seq).where(AuditRow.entity.startswith(prefix)).limit(1)
        return session.execute(query).first() is not None

    with evidence._read() as store:  # seeded once: any FMEA or tree event means it was
        session = store.session
        if Repository(session).meta("example") != "true":
            return False
        if seen("fmea:") and seen("tree:"):
            return False
    from safetycase.fta.store import seed_example_trees

    trees = [
        (example_tree_xml(name).decode("utf-8"), hazards) for name, hazards in EXAMPLE_TREES.items()
    ]
    with evidence._write() as (repo, _store):
        added = seed_example_fmea(repo)
        return seed_example_trees(repo, trees) or added
