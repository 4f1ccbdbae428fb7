"""Write the audit pack: every file into a staging folder beside the pack's, moved in only when
all were written, so a failed export leaves nothing, never a partial pack.

Besides `audit-pack.xlsx|html|pdf` the pack holds `head.json` (the chain head, for
`riseguard audit verify --against`), `signatures.json` (for any Ed25519 tool),
`safety-case.yaml` (gsn2x), and the safety-case diagram as SVG (and as PNG where Graphviz is
missing and the PDF shows the fallback drawing).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Literal

from device.files.atomic_write import write_atomically, write_text_atomically
from hazards.anchor import HEAD_FILE, head_document
from hazards.hazard import Hazard
from safetycase.evidence_service import EvidenceService
from safetycase.gsn import SafetyCase
from safetycase.gsn_export import (
    DiagramDrawer,
    DiagramFormat,
    dot_available,
    render_diagram,
    render_layouts,
    render_svgs,
    to_yaml,
)
from safetycase.pack.collect import collect
from safetycase.pack.model import AuditPack, PackOptions

AuditFormat = Literal["xlsx", "html", "pdf"]
SIGNATURES_FILE = "signatures.json"
GSN_FILE = "safety-case.yaml"


def signatures_document(hazards: Sequence[Hazard]) -> list[dict[str, object]]:
    """signatures.json: every signature, checkable with any Ed25519 tool without the database.

    Each signs the UTF-8 bytes of `riseguard-signature/1\n{hazard}\n{revision}\n{digest}\n
    {meaning}\n{signed_at}`; a signature made before keys existed has null key and signature.
    """
    return [
        {
            "hazard": hazard.id,
            "revision": sig.revision,
            "digest": sig.digest,
            "signer": sig.signer,
            "meaning": sig.meaning,
            "signed_at": sig.at,
            "public_key": sig.public_key or None,
            "signature": sig.signature or None,
        }
        for hazard in hazards
        for sig in hazard.signatures
    ]


def _head_document(pack: AuditPack) -> dict[str, object]:
    """head.json: the chain head of the pack, machine-readable, with what it was taken from."""
    return head_document(
        *pack.head,
        register=pack.register_url,
        document=pack.document_number,
        revision=pack.revision,
        generated_at=pack.generated_at,
        software=pack.software_version,
        audit=pack.audit.message,
        intact=pack.audit.intact,
        baseline=pack.baseline,
    )


def _diagram(
    case: SafetyCase, path: Path, fmt: DiagramFormat, fallback: DiagramDrawer | None
) -> None:
    """Draw the whole safety-case diagram into `path`, whole or not at all."""

    def draw(tmp: Path) -> None:
        render_diagram(case, tmp, fmt, fallback=fallback)

    write_atomically(path, draw)


def export_audit(
    service: EvidenceService,
    out_dir: Path,
    formats: Sequence[AuditFormat] = ("xlsx",),
    *,
    options: PackOptions | None = None,
    analyses: Path | None = None,
    rationales: Path | None = None,
    diagram: DiagramDrawer | None = None,
) -> list[Path]:
    """Write the audit pack into `out_dir`; the files written, in order.

    `diagram` draws the whole safety-case diagram when Graphviz `dot` is missing (the CLI and
    the TUI pass `figures.gsn_tree.draw_tree`); without `dot` the PDF shows that drawing in
    place of the GSN modules and fault trees."""
    pack = collect(
        service, options, analyses=analyses, rationales=rationales, drawings=dot_available()
    )
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.", dir=out_dir.parent))
    try:
        names = _write_pack(pack, staging, formats, diagram)
        for name in names:  # only a whole pack reaches out_dir
            os.replace(staging / name, out_dir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out_dir / name for name in names]


def _write_pack(
    pack: AuditPack,
    folder: Path,
    formats: Sequence[AuditFormat],
    diagram: DiagramDrawer | None,
) -> list[str]:
    """Every file of the pack into `folder`; their names, in the order written."""
    from safetycase.pack.html import write_html
    from safetycase.pack.pdf import write_pdf
    from safetycase.pack.xlsx import write_xlsx

    svg, png = folder / "safety-case.svg", folder / "safety-case.png"
    chosen = sorted(dict.fromkeys(formats), key=("xlsx", "html", "pdf").index)
    trees = [f for f in pack.figures if f.fault_tree]
    with ThreadPoolExecutor(max_workers=3) as pool:  # Graphviz runs while Python writes
        svg_job = pool.submit(_diagram, pack.case, svg, "svg", diagram)
        layouts = pool.submit(render_layouts, [f.dot for f in pack.figures])
        tree_svgs = pool.submit(render_svgs, [f.dot for f in trees])
        written = [svg]
        if "pdf" in chosen and not pack.figures:  # no Graphviz: the PDF shows the fallback's
            _diagram(pack.case, png, "png", diagram)
            written.append(png)
        for name, document in (
            (HEAD_FILE, json.dumps(_head_document(pack), indent=2) + "\n"),
            (SIGNATURES_FILE, _signatures_json(pack)),
            (GSN_FILE, to_yaml(pack.case)),
        ):
            write_text_atomically(folder / name, document)
            written.append(folder / name)
        writers: dict[str, Callable[[Path], None]] = {
            "xlsx": lambda tmp: write_xlsx(pack, tmp),
            "html": lambda tmp: write_html(pack, tmp, svg, tree_svgs.result()),
            "pdf": lambda tmp: write_pdf(
                pack, tmp, None if pack.figures else png, layouts.result()
            ),
        }
        svg_job.result()
        for fmt in chosen:
            target = folder / f"audit-pack.{fmt}"
            write_atomically(target, writers[fmt])
            written.append(target)
    return [p.name for p in written]


def _signatures_json(pack: AuditPack) -> str:
    document = signatures_document(pack.hazards)
    return json.dumps(document, indent=2, ensure_ascii=False) + "\n"
