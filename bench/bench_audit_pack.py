"""Benchmark of the audit pack: the example register exported as XLSX, HTML and PDF.

Target (issue 19): all three formats under 3 s for the example register (8.6 s before, with
matplotlib pages). Prints the time to collect the pack, each format on its own (each includes
collecting, the diagram, head.json, signatures.json and the gsn2x YAML), and the three in one
export, as the median of `--repeat` runs, wall and CPU.

    .venv/bin/python bench/bench_audit_pack.py [--repeat N]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from safetycase.audit_pack import AuditFormat, collect, export_audit
from safetycase.evidence_service import open_evidence

TARGET_ALL_S = 3.0


def _measure(work: Callable[[], object], repeat: int) -> tuple[float, float]:
    """Median wall and CPU seconds of `repeat` runs (after one warm-up run)."""
    work()
    walls, cpus = [], []
    for _ in range(repeat):
        wall, cpu = time.perf_counter(), time.process_time()
        work()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    return statistics.median(walls), statistics.median(cpus)


def main() -> None:
    """Build the example register in a temporary folder and time the exports."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        service = open_evidence(f"sqlite:///{root / 'register.db'}", "bench")
        cases: list[tuple[str, Callable[[], object]]] = [("collect", lambda: collect(service))]
        formats: list[AuditFormat] = ["xlsx", "html", "pdf"]
        for fmt in formats:
            cases.append((fmt, lambda fmt=fmt: export_audit(service, root / fmt, [fmt])))
        cases.append(("all three", lambda: export_audit(service, root / "all", formats)))
        print(f"{'what':<12} {'wall s':>8} {'cpu s':>8}  target")
        for name, work in cases:
            wall, cpu = _measure(work, args.repeat)
            target = f"< {TARGET_ALL_S:g} s" if name == "all three" else ""
            verdict = ("ok" if wall < TARGET_ALL_S else "SLOW") if target else ""
            print(f"{name:<12} {wall:>8.3f} {cpu:>8.3f}  {target} {verdict}".rstrip())
        pages = (root / "all" / "audit-pack.pdf").read_bytes().count(b"/Type /Page\n")
        print(f"PDF of the example register: {pages or 'n/a'} pages")


if __name__ == "__main__":
    main()
