"""How risk bands look on screen: one colour per band code, the same on every screen.

Text colours only (no background): in a table's cursor row the cursor's own colours take over,
so a band never draws dark text on a dark red block (the `intolerable` cell was 2:1).
"""

from __future__ import annotations

from rich.text import Text

from hazards.method import BandCode, RiskMethod, Score
from safetycase.tui.theme import BAD, MUTED, OK, WARN

BAND_STYLES: dict[str, str] = {
    "low": f"bold {OK}",
    "alarp": f"bold {WARN}",
    "intolerable": f"bold {BAD}",
}


def band_text(method: RiskMethod, band: BandCode | None, risk: int | None, width: int = 2) -> Text:
    """`R band` coloured by band (R right-aligned in `width`), or a dash without an estimate."""
    if band is None or risk is None:
        return Text("—", style=MUTED)
    return Text(f"{risk:>{width}} {method.band(band).label}", style=BAND_STYLES.get(band, ""))


def score_text(method: RiskMethod, score: Score) -> Text:
    """A computed score as coloured text."""
    return band_text(method, score.band, score.risk, width=0)
