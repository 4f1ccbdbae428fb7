"""`riseguard pl …`: JSON a reviewer can check, text output, and one-line errors with exit 2."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from safetycase.cli import COMMAND_MODULES, app
from safetycase.functional_safety.risk_graph import DEFAULT_MAPPING

runner = CliRunner()
MADE_UP = Path(__file__).parent / "data" / "annex_k_MADE_UP.csv"


def _run(*args: str) -> tuple[int, str, str]:
    result = runner.invoke(app, ["pl", *args])
    return result.exit_code, result.stdout, result.stderr


def _json(*args: str) -> Any:
    code, out, err = _run(*args, "--json")
    assert code == 0, err
    return json.loads(out)


def test_pl_loads_no_heavy_stack() -> None:
    """`riseguard pl` needs neither the database, the optimiser, the UI nor the supervisor (of
    which only `supervisor.cli_format`, the help and progress format both CLIs share, loads)."""
    heavy = {"sqlalchemy", "scipy", "textual", "matplotlib", "numpy", "statemachine"}
    code = (
        "import json, sys\n"
        "from safetycase.cli import app\n"
        "sys.argv = ['riseguard', 'pl', 'compute', '--category', '3', '--mttfd-years', '30',"
        " '--dcavg', '0.9', '--ccf', '70']\n"
        "try:\n"
        "    app()\n"
        "except SystemExit as e:\n"
        "    assert e.code in (0, None), e.code\n"
        "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('supervisor.'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    *_, top, supervised = out.stdout.strip().splitlines()
    assert set(json.loads(top)) & heavy == set()
    assert json.loads(supervised) in ([], ["supervisor.cli_format"])


def test_pl_is_registered_lazily() -> None:
    assert COMMAND_MODULES["pl"] == "safetycase.cli.pl"
    result = runner.invoke(app, ["--help"])
    assert result.exit_code == 0 and "pl" in result.stdout


@pytest.mark.parametrize(
    ("s", "f", "p", "plr"),
    [
        ("S1", "F1", "P1", "a"),
        ("S1", "F1", "P2", "b"),
        ("S1", "F2", "P1", "b"),
        ("S1", "F2", "P2", "c"),
        ("S2", "F1", "P1", "c"),
        ("S2", "F1", "P2", "d"),
        ("S2", "F2", "P1", "d"),
        ("S2", "F2", "P2", "e"),
    ],
)
def test_required_json(s: str, f: str, p: str, plr: str) -> None:
    assert _json("required", "--s", s, "--f", f, "--p", p) == {"s": s, "f": f, "p": p, "plr": plr}


def test_required_text_and_case() -> None:
    code, out, _ = _run("required", "--s", "s2", "--f", "f1", "--p", "p2")
    assert code == 0 and out == "PLr d: S2 F1 P2\n"


def test_required_from_register_scores() -> None:
    data = _json("required", "--scores", "S=4,F=3,Ps=2,A=3")
    assert data == {
        "s": "S2",
        "f": "F2",
        "p": "P2",
        "scores": {"S": 4, "F": 3, "Ps": 2, "A": 3},
        "mapping": DEFAULT_MAPPING.id,
        "plr": "e",
    }


def test_required_with_an_edited_mapping(tmp_path: Path) -> None:
    doc = DEFAULT_MAPPING.model_dump(mode="json")
    doc["id"] = "lenient-f"
    doc["rules"][1]["at_least"] = 4
    path = tmp_path / "m.json"
    path.write_text(json.dumps(doc), encoding="utf-8")
    data = _json("required", "--scores", "S=4,F=3,A=3", "--mapping", str(path))
    assert (data["f"], data["plr"], data["mapping"]) == ("F1", "d", "lenient-f")


def test_mapping_is_shown() -> None:
    code, out, _ = _run("mapping")
    assert code == 0 and "S2 when S ≥ 3, else S1" in out
    assert _json("mapping")["id"] == DEFAULT_MAPPING.id


def test_compute_json_has_the_keys_and_the_steps() -> None:
    data = _json(
        "compute", "--category", "3", "--mttfd-years", "25", "--mttfd-years", "40",
        "--dcavg", "93%", "--ccf", "70",
    )  # fmt: skip
    assert {"pl", "mttfd_band", "dc_band", "category_ok", "reasons"} <= data.keys()
    assert data["pl"] == "d" and data["category_ok"] is True
    assert data["mttfd_years_input"] == [25.0, 40.0]
    assert data["mttfd_years"] == pytest.approx(33.0769, abs=1e-4)
    assert (data["mttfd_band"], data["dc_band"], data["dcavg"]) == ("high", "medium", 0.93)
    assert data["reasons"] == ["Figure 5: Category 3, DCavg medium, MTTFd high → PL d"]


def test_dcavg_as_fraction_or_percentage_is_the_same() -> None:
    a = _json("compute", "--category", "2", "--mttfd-years", "20", "--dcavg", "0.6", "--ccf", "65")
    b = _json("compute", "--category", "2", "--mttfd-years", "20", "--dcavg", "60%", "--ccf", "65")
    assert a == b and a["dc_band"] == "low" and a["pl"] == "b"


def test_compute_not_covered_is_an_answer_not_an_error() -> None:
    data = _json(
        "compute", "--category", "4", "--mttfd-years", "25", "--dcavg", "0.93", "--ccf", "70"
    )
    assert data["category_ok"] is False and data["pl"] is None
    assert data["reasons"] == [
        "Category 4 needs MTTFd high (≥ 30 years), got medium",
        "Category 4 needs DCavg high (≥ 99 %), got 93.0% (medium)",
    ]


def test_compute_category_1_without_dc() -> None:
    data = _json("compute", "--category", "1", "--mttfd-years", "150")
    assert (data["pl"], data["mttfd_years"], data["dc_band"]) == ("c", 100.0, "none")
    assert data["notes"] == ["channel 1: 150 years capped at 100"]


def test_compute_text() -> None:
    code, out, _ = _run("compute", "--category", "B", "--mttfd-years", "12")
    assert code == 0
    assert out.splitlines()[:3] == [
        "Category B: MTTFd 12 years per channel (medium), DCavg not claimed (none), CCF —",
        "PL b",
        "  Figure 5: Category B, DCavg none, MTTFd medium → PL b",
    ]


def test_compute_with_the_made_up_annex_k() -> None:
    data = _json(
        "compute", "--category", "3", "--mttfd-years", "25", "--dcavg", "0.95", "--ccf", "70",
        "--annex-k", str(MADE_UP),
    )  # fmt: skip
    assert data["pfhd"]["pfhd"] == 2.22e-6 and data["pfhd"]["row_mttfd_years"] == 20.0
    assert data["pfhd"]["pl"] == "c"
    code, _, err = _run(
        "compute", "--category", "3", "--mttfd-years", "25", "--dcavg", "0.95", "--ccf", "70",
        "--annex-k", str(MADE_UP), "--annex-k-exact",
    )  # fmt: skip
    assert code == 2 and err.startswith("error: --annex-k:") and err.count("\n") == 1


def test_series_b10d_and_architecture() -> None:
    series = _json("series", "--pl", "d", "--pl", "d", "--pl", "d", "--pl", "d")
    assert (series["pl_low"], series["n_low"], series["pl"]) == ("d", 4, "c")
    b10d = _json("b10d", "--b10d", "2000000", "--d-op", "220", "--h-op", "16", "--t-cycle", "4")
    assert b10d["n_op_per_year"] == 3_168_000
    assert b10d["mttfd_years"] == pytest.approx(6.3131, abs=1e-4)
    assert b10d["mttfd_band"] == "low"
    arch = _json("architecture", "--channel", "software_loop")
    assert arch["max_category"] == "B"
    adding = {k: v["max_category"] for k, v in arch["adding"].items()}
    assert adding == {"controller_watchdog": "2", "driver_hwto": "4", "limit_switches": "4"}
    assert "SF-STROKE" in arch["adding"]["limit_switches"]["covers"]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("required", "--s", "S3", "--f", "F1", "--p", "P1"), "error: --s: expected S1 or S2"),
        (("required", "--s", "S1", "--f", "F1"), "error: --p: expected a value"),
        (("required", "--scores", "S=4", "--s", "S1"), "error: --scores: give either"),
        (("required", "--scores", "S4"), "error: --scores: expected KEY=score pairs"),
        (("required", "--scores", "S=4,F=3"), "error: --scores: scores: expected a value for A"),
        (("compute", "--mttfd-years", "3"), "error: --category: expected B, 1, 2, 3 or 4"),
        (("compute", "--category", "5", "--mttfd-years", "3"), "error: --category: expected one"),
        (("compute", "--category", "3"), "error: --mttfd-years: expected the channel MTTFd"),
        (("compute", "--category", "3", "--mttfd-years", "-1"), "error: --mttfd-years: expected"),
        (
            ("compute", "--category", "3", "--mttfd-years", "20", "--dcavg", "93"),
            "error: --dcavg: expected a fraction from 0 to 1 (0.93) or a percentage with its sign",
        ),
        (
            ("compute", "--category", "3", "--mttfd-years", "20", "--dcavg", "120%"),
            "error: --dcavg: expected a fraction",
        ),
        (
            ("compute", "--category", "3", "--mttfd-years", "20", "--ccf", "6.5"),
            "error: --ccf: expected a whole-number Annex F score from 0 to 100",
        ),
        (
            ("compute", "--category", "2", "--mttfd-years", "20", "--mttfd-years", "30"),
            "error: --mttfd-years: channels: expected 1 channel MTTFd value(s) for Category 2",
        ),
        (
            ("compute", "--category", "3", "--mttfd-years", "20", "--annex-k", "/nonexistent.csv"),
            "error: --annex-k:",
        ),
        (("series", "--pl", "f"), "error: --pl: expected one of a, b, c, d, e"),
        (("series",), "error: --pl: expected one PL"),
        (
            ("b10d", "--b10d", "1e6", "--d-op", "400", "--h-op", "8", "--t-cycle", "4"),
            "error: --d-op:",
        ),
        (("b10d", "--b10d", "1e6"), "error: --d-op: expected a number of days per year"),
        (("architecture", "--channel", "plc"), "error: --channel: expected one of software_loop"),
        (
            ("architecture", "--channel", "controller_watchdog"),
            "error: --channel: channels: expected at least one functional channel",
        ),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: tuple[str, ...], message: str) -> None:
    code, out, err = _run(*args)
    assert code == 2, (out, err)
    assert err.startswith(message), err
    assert err.count("\n") == 1 and out == ""
