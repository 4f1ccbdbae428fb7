"""The audit pack: the risk sheets in the care-robot project's form, with their proof.

The pack's parts live in `safetycase.pack` (model, sheets, front matter, writers, export); this
module is the entry point the CLI and the TUI call: `export_audit(service, out_dir, formats)`.
"""

from __future__ import annotations

from safetycase.pack.collect import collect
from safetycase.pack.export import (
    GSN_FILE,
    SIGNATURES_FILE,
    AuditFormat,
    export_audit,
    signatures_document,
)
from safetycase.pack.model import AuditPack, PackOptions, Table

__all__ = [
    "GSN_FILE",
    "SIGNATURES_FILE",
    "AuditFormat",
    "AuditPack",
    "PackOptions",
    "Table",
    "collect",
    "export_audit",
    "signatures_document",
]
