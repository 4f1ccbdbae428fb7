"""The safety case split into modules a page can hold: the top of the argument, one module per
hazard goal, and the safety functions' PL ≥ PLr argument.

Each module is itself a `SafetyCase` (its nodes, links to nodes outside cut), so the same DOT
export draws it. The top module ends at the strategies S1 (over the hazards) and S2 (over the
safety functions); each hazard goal and the S2 argument follow as modules of their own.
"""

from __future__ import annotations

from collections.abc import Iterable

from safetycase.gsn import SafetyCase


def _closure(case: SafetyCase, roots: Iterable[str]) -> list[str]:
    """The roots and everything below or in their context, in the case's order."""
    by_id = {n.id: n for n in case.nodes}
    seen: set[str] = set()
    stack = list(roots)
    while stack:
        node_id = stack.pop()
        if node_id in seen or node_id not in by_id:
            continue
        seen.add(node_id)
        node = by_id[node_id]
        stack.extend(node.supported_by)
        stack.extend(node.in_context_of)
    return [n.id for n in case.nodes if n.id in seen]


def _subset(case: SafetyCase, ids: list[str]) -> SafetyCase:
    """The nodes of `ids` with their links to nodes outside cut."""
    keep = set(ids)
    nodes = []
    for node in case.nodes:
        if node.id not in keep:
            continue
        nodes.append(
            node.model_copy(
                update={
                    "supported_by": tuple(c for c in node.supported_by if c in keep),
                    "in_context_of": tuple(c for c in node.in_context_of if c in keep),
                }
            )
        )
    return SafetyCase(top=ids[0], nodes=tuple(nodes), software_version=case.software_version)


def modules(case: SafetyCase) -> list[tuple[str, str, SafetyCase]]:
    """(name, title, module) for the top, each hazard goal, and the safety functions. The top
    module stops at the strategies: what each strategy argues over is a module of its own."""
    top = case.node(case.top)
    strategies = [case.node(s) for s in top.supported_by]
    head_ids = [top.id, *top.in_context_of, *(s.id for s in strategies)]
    hazard_goals = [g for s in strategies if s.id == "S1" for g in s.supported_by]
    out = [("gsn-top", "Safety case — top of the argument (G1, S1, S2)", _subset(case, head_ids))]
    for goal_id in hazard_goals:
        module = _subset(case, _closure(case, [goal_id]))
        out.append((f"gsn-{goal_id}", f"Safety case — module {goal_id} (under S1)", module))
    sf_strategies = [s.id for s in strategies if s.id != "S1"]
    if sf_strategies:
        module = _subset(case, _closure(case, sf_strategies))
        out.append(("gsn-safety-functions", "Safety case — safety functions (under S2)", module))
    return out
