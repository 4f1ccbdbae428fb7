"""The safety case in Goal Structuring Notation, computed from the register and the evidence.

Top goal (the robot is acceptably safe for its intended users) in the context of the intended
use and the risk method, under assumptions; a strategy over the hazards; a goal per hazard (its
residual risk is acceptable) with its ALARP rationale as justification; a goal per control; and
solutions: evidence matched by safety-function ID for supervisor controls and by explicit link
(`HZ-001:C2` or a hazard id) otherwise, plus the signed acceptance of the hazard's revision.
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum
from typing import TYPE_CHECKING

from pydantic import BaseModel, ConfigDict

from hazards.hazard import Control, Hazard, HazardStatus, assess
from hazards.method import RiskMethod
from safetycase.evidence import Evidence, Result
from safetycase.evidence_service import EvidenceService

if TYPE_CHECKING:
    from safetycase.analyses import LinkedTree, SafetyAnalyses
    from safetycase.functional_safety.records import SfVerdict

TOP_GOAL_TEXT = (
    "The sit-to-stand robot is acceptably safe for its intended users: stage-2 independence "
    "(can bear weight, needs help to rise), body height 140–190 cm, up to about 80 kg, indoor use"
)
INTENDED_USE = (
    "Intended use: non-wearable seat robot that reproduces natural standing-up motion; users at "
    "stage 2 of independence, 140–190 cm tall, up to about 80 kg; indoors (hospitals, welfare "
    "facilities, homes, public seating), about 30–200 uses a day, a caregiver in attendance"
)
ASSUMPTIONS = (
    "The register's hazard list is complete for the intended use (ISO 12100 / ISO 13482 "
    "hazard identification); the seeded example is to be reviewed, not relied on",
    "Verification runs against the simulated plant represent the device's behaviour for the "
    "safety functions they exercise (same kinematics, limits and supervisor code)",
)


class GsnType(StrEnum):
    """GSN core element types, with their gsn2x id prefixes."""

    GOAL = "goal"
    STRATEGY = "strategy"
    SOLUTION = "solution"
    CONTEXT = "context"
    ASSUMPTION = "assumption"
    JUSTIFICATION = "justification"

    @property
    def prefix(self) -> str:
        """The gsn2x id prefix of the type."""
        return {
            "goal": "G",
            "strategy": "S",
            "solution": "Sn",
            "context": "C",
            "assumption": "A",
            "justification": "J",
        }[self.value]


class Support(StrEnum):
    """How well an element is argued: what the diagram colours and the gaps list."""

    SUPPORTED = "supported"  # goal/strategy: everything below holds; solution: passing, current
    UNSUPPORTED = "unsupported"  # developed, but something below does not hold
    UNDEVELOPED = "undeveloped"  # goal/strategy with nothing below it
    FAILING = "failing"  # solution: the evidence failed its criteria
    STALE = "stale"  # solution: evidence from another software version
    OPEN = "open"  # solution: a campaign under way (not yet judged)
    CONTEXT = "context"  # context, assumption, justification: not judged


class GsnNode(BaseModel):
    """One element: id, type, text, links, how well it is supported, and the item it stands for."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    id: str
    type: GsnType
    text: str
    supported_by: tuple[str, ...] = ()
    in_context_of: tuple[str, ...] = ()
    support: Support
    ref: str | None = None  # hazard id, control id (HZ-001/C-0002), evidence id: where to jump

    @property
    def undeveloped(self) -> bool:
        """Whether it is a goal or strategy with nothing below it (GSN's undeveloped diamond)."""
        return self.support is Support.UNDEVELOPED


class SafetyCase(BaseModel):
    """The computed argument: its elements (top goal first) and the version it was built on."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    top: str
    nodes: tuple[GsnNode, ...]
    software_version: str

    def node(self, node_id: str) -> GsnNode:
        """The element with this id (KeyError if none)."""
        for node in self.nodes:
            if node.id == node_id:
                return node
        raise KeyError(node_id)

    def of_type(self, kind: GsnType) -> list[GsnNode]:
        """Every element of one type, in order."""
        return [n for n in self.nodes if n.type is kind]

    def counts(self) -> dict[str, int]:
        """How many elements have each support value."""
        out: dict[str, int] = {}
        for node in self.nodes:
            out[node.support.value] = out.get(node.support.value, 0) + 1
        return out

    @property
    def supported(self) -> bool:
        """Whether the top goal is supported."""
        return self.node(self.top).support is Support.SUPPORTED


def evidence_for_control(
    hazard: Hazard, index: int, control: Control, evidence: Sequence[Evidence]
) -> list[Evidence]:
    """The records supporting a control: by its safety function ID, or linked to its id."""
    ref = control.id
    return [
        e
        for e in evidence
        if ref in e.controls
        or (control.safety_function is not None and control.safety_function in e.safety_functions)
    ]


def control_goal_id(control: Control) -> str:
    """The GSN goal of a control, named by its stable id (`G-HZ-001-C-0002`)."""
    return "G-" + control.id.replace("/", "-")


def evidence_for_hazard(hazard: Hazard, evidence: Sequence[Evidence]) -> list[Evidence]:
    """The records linked to the hazard as a whole (not to one of its controls)."""
    return [e for e in evidence if hazard.id in e.hazards]


def current_acceptance(hazard: Hazard) -> str | None:
    """A line about the acceptance signature on the current revision, or None if unsigned."""
    if hazard.status is not HazardStatus.ACCEPTED:
        return None
    for sig in reversed(hazard.signatures):
        if sig.meaning == "accepted" and sig.revision == hazard.revision:
            return f"accepted by {sig.signer} at {sig.at[:19]}Z, revision {sig.revision}"
    return None


def _solution_support(record: Evidence) -> Support:
    if record.result is Result.FAIL:
        return Support.FAILING
    if record.stale:
        return Support.STALE
    if record.result is Result.OPEN:
        return Support.OPEN
    return Support.SUPPORTED


def _combine(children: Sequence[Support]) -> Support:
    if not children:
        return Support.UNDEVELOPED
    if all(c in (Support.SUPPORTED, Support.CONTEXT) for c in children):
        return Support.SUPPORTED
    return Support.UNSUPPORTED


def _short(text: str, limit: int = 110) -> str:
    text = " ".join(text.split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


def _hazard_support(hazard: Hazard, children: list[str], child_support: list[Support]) -> Support:
    """Undeveloped only with nothing below (gsn2x V03: an undeveloped goal has no supporting
    elements); a hazard without controls but with evidence or an acceptance is developed, and
    unsupported, since its risk has no control measure."""
    if not children:
        return Support.UNDEVELOPED
    if not hazard.controls:
        return _combine([*child_support, Support.UNSUPPORTED])
    return _combine(child_support)


def build_safety_case(
    hazards: Sequence[Hazard],
    method: RiskMethod,
    evidence: Sequence[Evidence],
    software_version: str,
    functions: Sequence[SfVerdict] = (),
    analyses: SafetyAnalyses | None = None,
) -> SafetyCase:
    """The GSN argument for this register and evidence on this software version; with the
    safety functions' verdicts, a second strategy argues PL ≥ PLr for each of them; with the
    safety analyses, each hazard's goal cites the fault trees of its top event."""
    builder = _CaseBuilder(method, evidence, analyses)
    hazard_nodes = [builder.hazard_goal(hazard) for hazard in hazards]
    strategy_support = _combine([h.support for h in hazard_nodes])
    sf_nodes = _function_nodes(functions)
    ordered = _head(method, [h.id for h in hazard_nodes], strategy_support, sf_nodes)
    for hnode in hazard_nodes:
        ordered.append(hnode)
        for child in hnode.in_context_of:
            ordered.append(builder.nodes[child])
        for child in hnode.supported_by:
            if child in builder.nodes:
                ordered.append(builder.nodes[child])
    ordered.extend(sf_nodes[1:])  # S2's goals and their solutions
    # solutions are never in `nodes`
    ordered.extend(s for _, s in sorted(builder.solutions.items()))
    return SafetyCase(top="G1", nodes=tuple(ordered), software_version=software_version)


class _CaseBuilder:
    """The hazard goals under construction: their control goals and justifications (`nodes`)
    and the solutions, each record's once (`solutions`)."""

    def __init__(
        self,
        method: RiskMethod,
        evidence: Sequence[Evidence],
        analyses: SafetyAnalyses | None = None,
    ) -> None:
        self.method = method
        self.evidence = evidence
        self.nodes: dict[str, GsnNode] = {}
        self.solutions: dict[str, GsnNode] = {}
        self.trees: dict[str, list[LinkedTree]] = {}
        self.uncovered: dict[str, list[str]] = {}  # tree name -> uncovered single points
        if analyses is not None:
            for linked in analyses.trees:
                for hid in linked.hazards:
                    self.trees.setdefault(hid, []).append(linked)
            for point in analyses.single_points():
                if not point.covered:
                    name = point.tree.tree.name
                    self.uncovered.setdefault(name, []).append(point.event.name)

    def tree_solution(self, linked: LinkedTree) -> tuple[str, Support]:
        """The id and support of a fault tree's solution: supported unless a single point of
        failure of its top event is covered by no safety function."""
        name = linked.tree.name
        node_id = f"Sn-FTA-{name}"
        uncovered = self.uncovered.get(name, [])
        how = Support.UNSUPPORTED if uncovered else Support.SUPPORTED
        if node_id not in self.solutions:
            a = linked.analysis
            spofs = a.single_points_of_failure
            text = (
                f"fault tree {name}: '{a.top_event}' P={a.probability_exact:.2e}, "
                f"{len(a.minimal_cut_sets)} minimal cut sets, single points: "
                + (", ".join(spofs) if spofs else "none")
                + (f" [uncovered: {', '.join(uncovered)}]" if uncovered else "")
            )
            self.solutions[node_id] = GsnNode(
                id=node_id, type=GsnType.SOLUTION, text=_short(text), support=how
            )
        return node_id, how

    def solution(self, record: Evidence) -> str:
        """The id of the record's solution (made the first time it is asked for)."""
        node_id = f"Sn-{record.id}"
        if node_id not in self.solutions:
            how = _solution_support(record)
            mark = {
                Support.FAILING: " [FAIL]",
                Support.STALE: f" [STALE: v{record.software_version}]",
                Support.OPEN: " [OPEN]",
            }.get(how, "")
            self.solutions[node_id] = GsnNode(
                id=node_id,
                type=GsnType.SOLUTION,
                text=_short(f"{record.id} {record.kind.value}: {record.title} — {record.summary()}")
                + mark,
                support=how,
                ref=record.id,
            )
        return node_id

    def hazard_goal(self, hazard: Hazard) -> GsnNode:
        """The goal that a hazard's risk is acceptable, over its controls, evidence and
        acceptance, in the context of its ALARP rationale."""
        assessment = assess(hazard, self.method)
        final = assessment.residual or assessment.initial
        which = "residual" if assessment.residual is not None else "initial (no residual yet)"
        children: list[str] = []
        child_support: list[Support] = []
        for index, control in enumerate(hazard.controls, start=1):
            goal = self._control_goal(hazard, index, control)
            children.append(goal.id)
            child_support.append(goal.support)
        for record in evidence_for_hazard(hazard, self.evidence):
            children.append(self.solution(record))
            child_support.append(Support.SUPPORTED if record.supports else Support.UNSUPPORTED)
        for linked in self.trees.get(hazard.id, []):
            node_id, how = self.tree_solution(linked)
            children.append(node_id)
            child_support.append(how)
        self._acceptance(hazard, children, child_support)
        context = self._justification(hazard)
        if not context and final.band == "alarp":
            child_support.append(Support.UNSUPPORTED)  # ALARP without rationale
        if final.band == "intolerable":
            child_support.append(Support.UNSUPPORTED)
        return GsnNode(
            id=f"G-{hazard.id}",
            type=GsnType.GOAL,
            text=_short(
                f"{hazard.id} {hazard.title}: {which} risk R={final.risk} "
                f"({self.method.band(final.band).label}) is acceptable",
                160,
            ),
            supported_by=tuple(children),
            in_context_of=tuple(context),
            support=_hazard_support(hazard, children, child_support),
            ref=hazard.id,
        )

    def _control_goal(self, hazard: Hazard, index: int, control: Control) -> GsnNode:
        """The goal that a control is effective, over the solutions of its evidence."""
        ref = control.id
        goal_id = control_goal_id(control)
        records = evidence_for_control(hazard, index, control, self.evidence)
        sn_ids = [self.solution(r) for r in records]
        sf = f" [{control.safety_function}]" if control.safety_function else ""
        if not records:
            support = Support.UNDEVELOPED
        elif any(r.supports for r in records):
            support = Support.SUPPORTED
        else:
            support = Support.UNSUPPORTED
        goal = GsnNode(
            id=goal_id,
            type=GsnType.GOAL,
            text=_short(f"{ref} ({control.step.value}){sf} is effective: {control.description}"),
            supported_by=tuple(sn_ids),
            support=support,
            ref=ref,
        )
        self.nodes[goal_id] = goal
        return goal

    def _acceptance(
        self, hazard: Hazard, children: list[str], child_support: list[Support]
    ) -> None:
        """The signed acceptance of the current revision as a solution; unsigned, the goal
        cannot hold (a hazard without controls or acceptance adds nothing)."""
        acceptance = current_acceptance(hazard)
        if acceptance:
            acc_id = f"Sn-{hazard.id}-ACC"
            self.solutions[acc_id] = GsnNode(
                id=acc_id,
                type=GsnType.SOLUTION,
                text=f"Signed acceptance of {hazard.id}: {acceptance}",
                support=Support.SUPPORTED,
                ref=hazard.id,
            )
            children.append(acc_id)
            child_support.append(Support.SUPPORTED)
        elif hazard.controls:
            child_support.append(Support.UNSUPPORTED)

    def _justification(self, hazard: Hazard) -> list[str]:
        """The hazard's ALARP rationale as a justification in its context (none if blank)."""
        if not hazard.rationale.strip():
            return []
        j_id = f"J-{hazard.id}"
        self.nodes[j_id] = GsnNode(
            id=j_id,
            type=GsnType.JUSTIFICATION,
            text=_short(f"ALARP rationale: {hazard.rationale}", 160),
            support=Support.CONTEXT,
            ref=hazard.id,
        )
        return [j_id]


def _function_nodes(functions: Sequence[SfVerdict]) -> list[GsnNode]:
    """S2 over one goal "PL ≥ PLr" per safety function, each over its PL assessment; a
    function with neither PLr nor PL is an undeveloped goal. Empty without functions."""
    if not functions:
        return []
    goals: list[GsnNode] = []
    solutions: list[GsnNode] = []
    for v in functions:
        plr = v.plr.plr.value if v.plr else "?"
        pl = v.result.pl.value if v.result and v.result.pl else "?"
        below: tuple[str, ...] = ()
        support = Support.UNDEVELOPED
        if v.result is not None:
            sn_id = f"Sn-{v.id}-PL"
            text = f"{v.id} PL assessment (ISO 13849-1 simplified method): PL {pl}"
            problems = "; ".join(v.problems)
            solutions.append(
                GsnNode(
                    id=sn_id,
                    type=GsnType.SOLUTION,
                    text=_short(f"{text} — {problems}" if problems else text, 160),
                    support=Support.SUPPORTED if v.meets else Support.FAILING,
                    ref=v.id,
                )
            )
            below, support = (sn_id,), Support.SUPPORTED if v.meets else Support.UNSUPPORTED
        goals.append(
            GsnNode(
                id=f"G-{v.id}",
                type=GsnType.GOAL,
                text=_short(f"{v.id} achieves PL {pl} ≥ its PLr {plr}", 160),
                supported_by=below,
                support=support,
                ref=v.id,
            )
        )
    strategy = GsnNode(
        id="S2",
        type=GsnType.STRATEGY,
        text=f"Argument over each of the {len(goals)} safety functions: the Performance Level "
        "achieved is at least the required one (ISO 13849-1)",
        supported_by=tuple(g.id for g in goals),
        support=_combine([g.support for g in goals]),
    )
    return [strategy, *goals, *solutions]


def _head(
    method: RiskMethod,
    hazard_goals: list[str],
    support: Support,
    sf_nodes: Sequence[GsnNode] = (),
) -> list[GsnNode]:
    """The top goal, the strategy over the hazard goals (and the one over the safety
    functions, when given), and their context and assumptions."""
    bands = ", ".join(
        f"{b.label} from R={b.min_risk}" for b in method.bands if b.min_risk is not None
    )
    method_text = f"Risk method: {method.name}; R = {method.formula}"
    strategies = ("S1", "S2") if sf_nodes else ("S1",)
    top_support = _combine([support, sf_nodes[0].support]) if sf_nodes else support
    return [
        GsnNode(
            id="G1",
            type=GsnType.GOAL,
            text=TOP_GOAL_TEXT,
            supported_by=strategies,
            in_context_of=("C1", "C2", "A1", "A2"),
            support=top_support,
        ),
        GsnNode(
            id="S1",
            type=GsnType.STRATEGY,
            text=f"Argument over each of the {len(hazard_goals)} hazards of the risk register: "
            f"each residual risk is acceptable under the risk method",
            supported_by=tuple(hazard_goals),
            support=support,
        ),
        *sf_nodes[:1],
        GsnNode(id="C1", type=GsnType.CONTEXT, text=INTENDED_USE, support=Support.CONTEXT),
        GsnNode(
            id="C2",
            type=GsnType.CONTEXT,
            text=_short(f"{method_text}; bands {bands}" if bands else method_text, 200),
            support=Support.CONTEXT,
        ),
        GsnNode(id="A1", type=GsnType.ASSUMPTION, text=ASSUMPTIONS[0], support=Support.CONTEXT),
        GsnNode(id="A2", type=GsnType.ASSUMPTION, text=ASSUMPTIONS[1], support=Support.CONTEXT),
    ]


def compute_safety_case(
    service: EvidenceService, analyses: SafetyAnalyses | None = None
) -> SafetyCase:
    """The safety case of an open register and its evidence, on the running version, with the
    PL ≥ PLr argument over its safety-function records and the fault trees of the analyses
    (the register's own unless others are given)."""
    from safetycase.analyses import register_analyses
    from safetycase.sf_service import SafetyFunctionService

    register = service.register
    functions = [v for _, v in SafetyFunctionService(service).verdicts()]
    return build_safety_case(
        register.hazards(),
        register.method,
        service.list_evidence(),
        service.running,
        functions,
        analyses if analyses is not None else register_analyses(service),
    )
