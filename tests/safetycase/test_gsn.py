"""The safety case computed from the seeded register, and its gaps as things are added."""

from __future__ import annotations

from hazards.hazard import Control, ControlStep, Estimate, HazardCategory, HazardDraft, assess
from hazards.roles import Role
from hazards.service import open_register
from safetycase.evidence import EvidenceDraft, VerificationDetails
from safetycase.evidence_service import EvidenceService
from safetycase.gaps import GapKind, compute_gaps
from safetycase.gsn import GsnType, Support, compute_safety_case
from tests.hazards.conftest import give_key


def _kinds(service: EvidenceService, item: str) -> set[GapKind]:
    return {g.kind for g in compute_gaps(service) if g.item == item}


def test_seeded_register_gives_the_gsn_structure(service: EvidenceService) -> None:
    case = compute_safety_case(service)
    hazards = service.register.hazards()
    top = case.node("G1")
    assert "140–190 cm" in top.text and "80 kg" in top.text and "indoor" in top.text
    assert top.supported_by == ("S1", "S2")
    functions = case.node("S2").supported_by
    assert "G-SF-SYNC" in functions and "G-SF-FEEDBACK" in functions
    sync = case.node("G-SF-SYNC")  # PL a from its EXAMPLE subsystems, PLr e from HZ-001
    assert sync.text == "SF-SYNC achieves PL a ≥ its PLr e" and sync.support is Support.UNSUPPORTED
    assert case.node("Sn-SF-SYNC-PL").support is Support.FAILING
    assert case.node("G-SF-ESTOP").undeveloped  # no subsystems recorded: nothing below
    assert {case.node(c).type for c in top.in_context_of} == {GsnType.CONTEXT, GsnType.ASSUMPTION}
    assert "S * (F + Ps + A)" in case.node("C2").text
    assert case.node("S1").supported_by == tuple(f"G-{h.id}" for h in hazards)
    for hazard in hazards:
        goal = case.node(f"G-{hazard.id}")
        final = assess(hazard, service.register.method)
        assert f"R={(final.residual or final.initial).risk}" in goal.text
        controls = [c for c in goal.supported_by if c.startswith(f"G-{hazard.id}-C")]
        assert len(controls) == len(hazard.controls)
        # no evidence yet: every control goal is undeveloped
        assert all(case.node(c).undeveloped for c in controls)
        if hazard.rationale:
            assert case.node(f"J-{hazard.id}").type is GsnType.JUSTIFICATION
    assert not case.supported


def test_verification_evidence_is_matched_by_safety_function_id(
    service: EvidenceService,
) -> None:
    record = service.add(
        EvidenceDraft(
            title="SF-SYNC campaign",
            details=VerificationDetails(safety_function="SF-SYNC", runs=20, passes=20),
        ),
        source="test:sync",
    )
    case = compute_safety_case(service)
    hz001 = service.register.get("HZ-001")
    index = next(i for i, c in enumerate(hz001.controls, 1) if c.safety_function == "SF-SYNC")
    goal = case.node(f"G-HZ-001-C-{index:04d}")
    assert goal.supported_by == (f"Sn-{record.id}",)
    assert goal.support is Support.SUPPORTED
    assert case.node(f"Sn-{record.id}").type is GsnType.SOLUTION


def test_failing_and_stale_solutions_leave_the_control_unsupported(
    service: EvidenceService,
) -> None:
    service.add(
        EvidenceDraft(
            title="old",
            software_version="0.0.1",
            details=VerificationDetails(safety_function="SF-ESTOP", runs=3, passes=3),
        ),
        source="t:old",
    )
    service.add(
        EvidenceDraft(
            title="failing",
            details=VerificationDetails(safety_function="SF-THERMAL", runs=3, passes=2),
        ),
        source="t:fail",
    )
    case = compute_safety_case(service)
    records = [n for n in case.of_type(GsnType.SOLUTION) if (n.ref or "").startswith("EV-")]
    stale = [n for n in records if n.support is Support.STALE]
    failing = [n for n in records if n.support is Support.FAILING]
    assert len(stale) == 1 and "[STALE: v0.0.1]" in stale[0].text
    assert len(failing) == 1 and "[FAIL]" in failing[0].text
    kinds = {g.kind for g in compute_gaps(service)}
    assert {GapKind.EVIDENCE_STALE, GapKind.EVIDENCE_FAILING} <= kinds


def test_gaps_appear_and_disappear(service: EvidenceService) -> None:
    register = service.register
    register.add(
        HazardDraft(
            id="HZ-100",
            title="Seat cover slips",
            category=HazardCategory.MECHANICAL,
            initial=Estimate(scores={"S": 1, "F": 2, "Ps": 1, "A": 1}),
        )
    )
    assert _kinds(service, "HZ-100") == {
        GapKind.HAZARD_WITHOUT_CONTROLS,
        GapKind.UNSIGNED_ACCEPTANCE,
    }
    assert compute_safety_case(service).node("G-HZ-100").undeveloped

    hazard = register.add_control(
        "HZ-100", 1, Control(step=ControlStep.DESIGN, description="Non-slip cover fabric")
    )
    assert GapKind.HAZARD_WITHOUT_CONTROLS not in _kinds(service, "HZ-100")
    assert _kinds(service, "HZ-100/C-0001") == {GapKind.CONTROL_WITHOUT_EVIDENCE}

    service.add_document("cover inspection", document_type="inspection", controls=["HZ-100/C-0001"])
    assert _kinds(service, "HZ-100/C-0001") == set()

    # residual in the ALARP band without a rationale
    hazard = register.score("HZ-100", hazard.revision, residual={"S": 3, "F": 2})
    assert GapKind.ALARP_WITHOUT_RATIONALE in _kinds(service, "HZ-100")
    hazard = register.edit("HZ-100", hazard.revision, {"rationale": "cover replaced yearly"})
    assert GapKind.ALARP_WITHOUT_RATIONALE not in _kinds(service, "HZ-100")

    # signed acceptance by a reviewer who did not author the change
    register.add_user("rita", Role.REVIEWER)
    rita = open_register(service.url, "rita")
    give_key(rita)
    rita.accept("HZ-100", hazard.revision, "ALARP accepted")
    assert _kinds(service, "HZ-100") == set()
    assert compute_safety_case(service).node("G-HZ-100").support is Support.SUPPORTED
    assert "Sn-HZ-100-ACC" in compute_safety_case(service).node("G-HZ-100").supported_by


def test_a_link_to_a_control_that_does_not_exist_is_a_gap(service: EvidenceService) -> None:
    record = service.add_document("stray", controls=["HZ-001/C-0009"])
    gaps = [g for g in compute_gaps(service) if g.kind is GapKind.BROKEN_LINK]
    assert [(g.item, "HZ-001/C-0009" in g.message) for g in gaps] == [(record.id, True)]
