"""Exports of the safety case: gsn2x YAML, Mermaid, and SVG/PNG diagrams (dot and fallback)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

from safetycase.evidence import EvidenceDraft, VerificationDetails
from safetycase.evidence_service import EvidenceService
from safetycase.figures.gsn_tree import draw_tree
from safetycase.gsn import SafetyCase, compute_safety_case
from safetycase.gsn_export import dot_available, render_diagram, to_dot, to_mermaid, to_yaml

GSN2X_ID = re.compile(r"^(G|S|Sn|C|A|J)[-_A-Za-z0-9]*$")


@pytest.fixture
def case(service: EvidenceService) -> SafetyCase:
    service.add(
        EvidenceDraft(
            title="sync",
            details=VerificationDetails(safety_function="SF-SYNC", runs=2, passes=2),
        ),
        source="t:sync",
    )
    return compute_safety_case(service)


def test_yaml_has_the_gsn2x_structure(case: SafetyCase) -> None:
    doc = yaml.safe_load(to_yaml(case))
    module = doc.pop("module")  # gsn2x's module block: name, brief, charWrap for long texts
    assert module["name"] == "riseguard" and module["charWrap"] == 40
    assert next(iter(doc)) == "G1"
    assert set(doc) == {n.id for n in case.nodes}
    for node_id, entry in doc.items():
        assert GSN2X_ID.match(node_id), node_id
        assert isinstance(entry["text"], str) and entry["text"]
        assert set(entry) <= {"text", "supportedBy", "inContextOf", "undeveloped", "url"}
        for child in entry.get("supportedBy", []) + entry.get("inContextOf", []):
            assert child in doc, f"{node_id} refers to missing {child}"
    assert doc["G1"]["supportedBy"] == ["S1", "S2"]
    assert doc["G1"]["inContextOf"] == ["C1", "C2", "A1", "A2"]
    undeveloped = {k for k, v in doc.items() if v.get("undeveloped") is True}
    assert undeveloped == {n.id for n in case.nodes if n.undeveloped}
    assert all(doc[k].get("supportedBy") is None for k in undeveloped)
    assert any(k.startswith("Sn-EV-") for k in doc)
    for node_id, entry in doc.items():  # each solution links to its evidence's row in the pack
        if node_id.startswith("Sn-EV-"):
            assert entry["url"] == f"audit-pack.html#{node_id[3:]}"


def test_mermaid_has_every_node_and_edge(case: SafetyCase) -> None:
    text = to_mermaid(case)
    lines = text.splitlines()
    assert lines[0] == "flowchart TB"
    assert "    G1 --> S1" in lines
    assert "    G1 -.-> C1" in lines
    edges = sum(len(n.supported_by) + len(n.in_context_of) for n in case.nodes)
    assert sum(1 for line in lines if "-->" in line or "-.->" in line) == edges
    assert "classDef undeveloped" in text and "◇ undeveloped" in text


def test_png_by_the_matplotlib_fallback(case: SafetyCase, tmp_path: Path) -> None:
    path = tmp_path / "case.png"
    assert (
        render_diagram(case, path, "png", engine="matplotlib", fallback=draw_tree) == "matplotlib"
    )
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert path.stat().st_size > 50_000


@pytest.mark.skipif(not dot_available(), reason="graphviz `dot` is not on PATH")
def test_svg_and_png_by_graphviz(case: SafetyCase, tmp_path: Path) -> None:
    svg = tmp_path / "case.svg"
    assert render_diagram(case, svg, "svg") == "dot"
    body = svg.read_text(encoding="utf-8").replace("&#45;", "-")
    assert "<svg" in body and "G-HZ-001" in body
    png = tmp_path / "case.png"
    render_diagram(case, png, "png", engine="dot")
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert to_dot(case).count("__undeveloped") == 2 * sum(1 for n in case.nodes if n.undeveloped)


def gsn2x_rule_violations(doc: dict[str, dict[str, object]]) -> list[str]:
    """gsn2x 4.3's validation rules V02-V06 (doc/src/checks.md) over a parsed YAML document."""
    problems = []
    elements = {k: v for k, v in doc.items() if k != "module"}
    for node_id, entry in elements.items():
        kind = re.match(r"^(Sn|G|S|C|A|J)", node_id)
        assert kind is not None, node_id
        below = list(entry.get("supportedBy", []))  # type: ignore[call-overload]
        context = list(entry.get("inContextOf", []))  # type: ignore[call-overload]
        if kind.group(1) in ("G", "S"):
            if entry.get("undeveloped") and below:
                problems.append(f"V03 {node_id}: undeveloped with supporting elements")
            if not entry.get("undeveloped") and not below:
                problems.append(f"V02 {node_id}: neither undeveloped nor supported")
        for ref in below + context:
            if ref not in elements:
                problems.append(f"V04 {node_id}: {ref} is not an element")
            elif ref in below and re.match(r"^(C|A|J)", ref):
                problems.append(f"V04 {node_id}: {ref} cannot support")
        if len(set(below)) != len(below) or len(set(context)) != len(context):
            problems.append(f"V05 {node_id}: duplicate references")
        if node_id in below + context:
            problems.append(f"V06 {node_id}: refers to itself")
    return problems


def test_a_register_with_awkward_cases_passes_the_gsn2x_rules(service: EvidenceService) -> None:
    from hazards.hazard import Estimate, HazardCategory, HazardDraft
    from hazards.roles import Role
    from hazards.service import open_register
    from tests.hazards.conftest import give_key

    register = service.register
    long_title = "Seat cover slips when *wet* or _soiled_ " + "and the user slides forward " * 5
    register.add(
        HazardDraft(
            id="HZ-100",
            title=long_title.strip(),
            category=HazardCategory.MECHANICAL,
            initial=Estimate(scores={"S": 1, "F": 2, "Ps": 1, "A": 1}),
        )
    )
    service.add_document("cover slip test", document_type="inspection", hazards=["HZ-100"])
    register.add(
        HazardDraft(
            id="HZ-101",
            title="Armrest paint flakes",
            category=HazardCategory.MATERIAL,
            initial=Estimate(scores={"S": 1, "F": 1, "Ps": 1, "A": 1}),
        )
    )
    from hazards.hazard import Control, ControlStep

    many = tuple(
        Control(step=ControlStep.SAFEGUARD, description=f"guard {i}") for i in range(1, 12)
    )
    for hazard_id in ("HZ-999", "HZ-1000"):  # C10 after C2, HZ-1000 after HZ-999
        register.add(
            HazardDraft(
                id=hazard_id,
                title="Guarded many times",
                category=HazardCategory.MECHANICAL,
                initial=Estimate(scores={"S": 1, "F": 1, "Ps": 1, "A": 1}),
                controls=many,
            )
        )
    service.add_document("guard 10 check", document_type="inspection", controls=["HZ-999/C-0010"])
    register.add_user("rita", Role.REVIEWER)
    rita = open_register(service.url, "rita")
    give_key(rita)
    hz = register.get("HZ-101")
    rita.accept("HZ-101", hz.revision, "negligible: accepted")
    text = to_yaml(compute_safety_case(service))
    doc = yaml.safe_load(text)
    assert gsn2x_rule_violations(doc) == []
    below = doc["G-HZ-999"]["supportedBy"]
    assert below == [f"G-HZ-999-C-{i:04d}" for i in range(1, 12)]
    goals = doc["S1"]["supportedBy"]
    assert goals.index("G-HZ-999") < goals.index("G-HZ-1000")
    assert goals.index("G-HZ-101") < goals.index("G-HZ-999")
    evidence = doc["G-HZ-999-C-0010"]["supportedBy"]
    assert len(evidence) == 1 and doc[evidence[0]]["url"].startswith("audit-pack.html#EV-")
    assert doc["module"]["charWrap"] > 0 and doc["module"]["name"]
    hazard_text = doc["G-HZ-100"]["text"]
    assert " *wet*" not in hazard_text and " _soiled_" not in hazard_text  # no emphasis
    assert "wet" in hazard_text and "soiled" in hazard_text
