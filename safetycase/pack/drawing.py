"""A Graphviz drawing as a reportlab flowable: the xdot operations of `dot -Tjson` (polygons,
ellipses, Béziers, polylines, text with its font and alignment) replayed on the PDF canvas.

Graphviz lays the drawing out and says exactly what to draw; this only translates its
operations (xdot 1.7) into canvas calls, so the text stays text (searchable, sharp at any zoom)
and a page of drawing costs milliseconds. Scaled by `scale`; fonts map to the pack's DejaVu.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

from reportlab.lib import colors
from reportlab.platypus import Flowable

from safetycase.pack import fonts

_KEYS = ("_draw_", "_ldraw_", "_hdraw_", "_tdraw_", "_hldraw_", "_tldraw_")


def _colour(value: str) -> Any:
    """An xdot colour (#rrggbb, #rrggbbaa, or a name); None for a transparent one."""
    if value.startswith("#"):
        if len(value) == 9 and value[7:] == "00":
            return None
        return colors.HexColor(value[:7])
    try:
        return colors.toColor(value)
    except ValueError:
        return colors.black


def _operations(graph: dict[str, Any]) -> Iterator[list[dict[str, Any]]]:
    """Every list of operations in drawing order: the graph, then nodes, then edges."""
    for key in _KEYS:
        if key in graph:
            yield graph[key]
    for group in ("objects", "edges"):
        for item in graph.get(group, []):
            for key in _KEYS:
                if key in item:
                    yield item[key]


def size(graph: dict[str, Any]) -> tuple[float, float]:
    """The drawing's width and height in points (its bounding box)."""
    x0, y0, x1, y1 = (float(v) for v in graph["bb"].split(","))
    return x1 - x0, y1 - y0


class XdotDrawing(Flowable):  # type: ignore[misc]
    """A laid-out graph drawn at `scale` (1 = Graphviz's points)."""

    def __init__(self, graph: dict[str, Any], scale: float = 1.0) -> None:
        super().__init__()
        self.graph, self.scale = graph, scale
        self.width, self.height = (v * scale for v in size(graph))

    def wrap(self, available_width: float, available_height: float) -> tuple[float, float]:
        """Its scaled size (platypus asks before placing it)."""
        return self.width, self.height

    def draw(self) -> None:
        """Replay every operation on the canvas."""
        canvas = self.canv
        canvas.saveState()
        canvas.scale(self.scale, self.scale)
        for ops in _operations(self.graph):
            # xdot: every object's list starts from the default state (black pen, no fill,
            # width 1, solid line), so a thick red node does not leak into the next one
            state: dict[str, Any] = {
                "pen": colors.black,
                "fill": None,
                "font": fonts.REGULAR,
                "pt": 14.0,
            }
            canvas.setLineWidth(1)
            canvas.setDash()
            for op in ops:
                self._op(canvas, op, state)
        canvas.restoreState()

    def _op(self, canvas: Any, op: dict[str, Any], state: dict[str, Any]) -> None:
        kind = op["op"]
        if kind == "c":
            state["pen"] = _colour(op["color"])
        elif kind == "C":
            state["fill"] = _colour(op["color"])
        elif kind == "S":
            style = op["style"]
            canvas.setDash(3, 2) if style.startswith("dashed") else canvas.setDash()
            if style.startswith("setlinewidth("):
                canvas.setLineWidth(float(style[13:-1]))
        elif kind == "F":
            state["font"] = fonts.BOLD if "bold" in op["face"].lower() else fonts.REGULAR
            state["pt"] = float(op["size"])
        elif kind == "T":
            self._text(canvas, op, state)
        elif kind in ("P", "p", "L", "b", "B"):
            self._path(canvas, kind, op["points"], state)
        elif kind in ("E", "e"):
            cx, cy, rx, ry = op["rect"]
            fill = kind == "E" and state["fill"] is not None
            self._colours(canvas, state, fill)
            canvas.ellipse(
                cx - rx, cy - ry, cx + rx, cy + ry, stroke=state["pen"] is not None, fill=fill
            )

    @staticmethod
    def _colours(canvas: Any, state: dict[str, Any], fill: bool) -> None:
        if state["pen"] is not None:
            canvas.setStrokeColor(state["pen"])
        if fill:
            canvas.setFillColor(state["fill"])

    def _path(
        self, canvas: Any, kind: str, points: Sequence[Sequence[float]], state: dict[str, Any]
    ) -> None:
        fill = kind in ("P", "B") and state["fill"] is not None
        stroke = state["pen"] is not None
        if not (fill or stroke):
            return
        self._colours(canvas, state, fill)
        path = canvas.beginPath()
        path.moveTo(*points[0])
        if kind in ("b", "B"):
            for i in range(1, len(points) - 2, 3):
                path.curveTo(*points[i], *points[i + 1], *points[i + 2])
        else:
            for point in points[1:]:
                path.lineTo(*point)
        if kind in ("P", "p", "B"):
            path.close()
        canvas.drawPath(path, stroke=stroke, fill=fill)

    @staticmethod
    def _text(canvas: Any, op: dict[str, Any], state: dict[str, Any]) -> None:
        x, y = op["pt"]
        canvas.setFont(state["font"], state["pt"])
        canvas.setFillColor(state["pen"] or colors.black)
        text = op["text"]
        if op["align"] == "c":
            canvas.drawCentredString(x, y, text)
        elif op["align"] == "r":
            canvas.drawRightString(x, y, text)
        else:
            canvas.drawString(x, y, text)
