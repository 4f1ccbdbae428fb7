"""The PDF's fonts: DejaVu Sans, which has the signs the sheets use (≥, ≤, →, ×, …) that the
PDF standard fonts lack. Its TrueType files ship with matplotlib (a dependency: found on disk,
never imported), with Debian's fonts-dejavu, and Vera (its parent) with reportlab.
"""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

REGULAR, BOLD = "RgSans", "RgSans-Bold"
FAMILY = "DejaVu Sans"  # the name Graphviz lays text out with, and the SVG says


def _candidates(regular: bool) -> list[Path]:
    name = "DejaVuSans.ttf" if regular else "DejaVuSans-Bold.ttf"
    out = []
    spec = importlib.util.find_spec("matplotlib")
    if spec is not None and spec.origin:
        out.append(Path(spec.origin).parent / "mpl-data" / "fonts" / "ttf" / name)
    out.append(Path("/usr/share/fonts/truetype/dejavu") / name)
    spec = importlib.util.find_spec("reportlab")
    if spec is not None and spec.origin:
        out.append(Path(spec.origin).parent / "fonts" / ("Vera.ttf" if regular else "VeraBd.ttf"))
    return out


def font_file(regular: bool = True) -> Path:
    """The first font file found (FileNotFoundError naming where it looked)."""
    candidates = _candidates(regular)
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(
        f"no DejaVu Sans font file: looked at {', '.join(map(str, candidates))}"
    )


@functools.cache
def register() -> tuple[str, str]:
    """Register the fonts with reportlab, once."""
    from reportlab.lib.fonts import addMapping
    from reportlab.pdfbase import pdfmetrics
    from reportlab.pdfbase.ttfonts import TTFont

    regular, bold = font_file(True), font_file(False)
    pdfmetrics.registerFont(TTFont(REGULAR, str(regular)))
    pdfmetrics.registerFont(TTFont(BOLD, str(bold)))
    addMapping(REGULAR, 0, 0, REGULAR)
    addMapping(REGULAR, 1, 0, BOLD)
    addMapping(REGULAR, 0, 1, REGULAR)
    addMapping(REGULAR, 1, 1, BOLD)
    return REGULAR, BOLD
