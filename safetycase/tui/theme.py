"""The TUI's colours: one theme and the rich styles the panes draw text in, chosen for contrast.

Every text is drawn at a WCAG contrast of at least 4.5:1 against what it is drawn on, and the
focused widget differs from its unfocused look by at least 3:1 (an amber block with black text:
the cursor row of the focused table, the focused button, field or choice). Rich styles use these
hex colours rather than ANSI names (which the terminal's own palette decides) or `dim` (which
halves the contrast); tests/safetycase/tui/test_contrast.py measures what is rendered.
"""

from __future__ import annotations

from textual.theme import Theme

BACKGROUND = "#121212"
SURFACE = "#1e1e1e"
PANEL = "#262626"
FOREGROUND = "#e0e0e0"
FOCUS = "#ffb000"
"""The focus block: amber, 10:1 against the background, black text on it 11:1."""
FOCUS_TEXT = "#000000"
BLURRED_CURSOR = "#3a3a3a"
"""The cursor of a table without focus: 6:1 from the focus amber, white text on it 11:1."""

MUTED = "#a8a8a8"
"""Secondary text (ids, notes, units): 7:1 on the background, 5:1 on the blurred cursor."""
OK = "#5fd37f"
WARN = "#ffcc00"
BAD = "#ff7070"
"""Red text (intolerable, refused, lost): 6:1 on the background; black on the focus block."""
ALARM = "bold #ffffff on #b00020"
"""A stopped machine's state: white on deep red, 7:1."""
MOTION = "bold #000000 on #ffcc00"
"""A moving machine's state: black on yellow."""

RISEGUARD_THEME = Theme(
    name="riseguard",
    primary="#005fb8",
    secondary="#004578",
    accent=FOCUS,
    warning=WARN,
    error="#c62828",
    success="#2e7d32",
    foreground=FOREGROUND,
    background=BACKGROUND,
    surface=SURFACE,
    panel=PANEL,
    dark=True,
    variables={
        "text": FOREGROUND,
        "text-muted": MUTED,
        "text-disabled": "#9a9a9a",
        "text-primary": "#8cc4ff",
        "text-accent": FOCUS,
        "text-warning": WARN,
        "text-error": BAD,
        "text-success": OK,
        "block-cursor-background": FOCUS,
        "block-cursor-foreground": FOCUS_TEXT,
        "block-cursor-text-style": "bold",
        "block-cursor-blurred-background": BLURRED_CURSOR,
        "block-cursor-blurred-foreground": "#ffffff",
        "block-cursor-blurred-text-style": "none",
        "block-hover-background": "#333333",
        "button-foreground": FOREGROUND,
        "button-color-foreground": "#ffffff",
        "button-focus-text-style": "bold",
        "input-cursor-background": FOCUS_TEXT,
        "input-cursor-foreground": FOCUS,
        "input-selection-background": "#005fb8",
        "footer-key-foreground": FOCUS,
        "footer-description-foreground": FOREGROUND,
        "footer-foreground": FOREGROUND,
        "footer-background": PANEL,
        "scrollbar": "#6a6a6a",
        "scrollbar-hover": "#8a8a8a",
        "scrollbar-active": FOCUS,
        "scrollbar-background": SURFACE,
    },
)
