"""CPU instructions per control tick, counted by callgrind (repeatable on a busy machine).

Run: .venv/bin/python bench/bench_tick_instructions.py [--tree OLD_TREE] [--cycles A,B]

Wall-clock tick times move with the machine's load; instruction counts do not. The script runs
the same simulation (speed 5, 10 kg, seed 0) for A and for B cycles in a child Python under
`valgrind --tool=callgrind`, and divides the difference of the two instruction totals by the
difference of their tick counts: start-up, imports and planning cancel out, what remains is one
tick (read, the monitors, the chart, the write, the simulated plant). `--tree` runs the child
from another source tree (a `git archive` of an older commit), with this interpreter, so the two
are compared on one machine with the same Python and libraries.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CHILD = """
import sys
from supervisor.simulate import Scenario, SimulationRequest
sc = Scenario(SimulationRequest(cycles=int(sys.argv[1]), load_kg=10.0, speed=5, seed=0)).run()
print("TICKS", sc.result()["ticks"])
"""


def count(tree: Path, cycles: int) -> tuple[int, int]:
    """(instructions, ticks) of a run of `cycles` cycles from `tree`."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "callgrind.out"
        env = {**os.environ, "PYTHONPATH": str(tree), "PYTHONHASHSEED": "0"}
        cmd = [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            sys.executable,
            "-c",
            CHILD,
            str(cycles),
        ]
        res = subprocess.run(cmd, capture_output=True, text=True, cwd=tree, env=env, check=True)
    ticks = int(re.search(r"^TICKS (\d+)$", res.stdout, re.M).group(1))  # type: ignore[union-attr]
    collected = re.search(r"Collected : (\d+)", res.stderr)
    if collected is None:
        raise SystemExit(f"callgrind printed no total:\n{res.stderr[-2000:]}")
    return int(collected.group(1)), ticks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", type=Path, default=ROOT, help="source tree to measure")
    parser.add_argument("--cycles", default="1,3", help="the two cycle counts, A,B")
    args = parser.parse_args()
    a, b = (int(c) for c in args.cycles.split(","))
    ia, ta = count(args.tree.resolve(), a)
    ib, tb = count(args.tree.resolve(), b)
    per_tick = (ib - ia) / (tb - ta)
    print(
        f"{args.tree}: {per_tick / 1000:.1f}k instructions per tick "
        f"({a} cycles: {ia:,} in {ta} ticks; {b} cycles: {ib:,} in {tb} ticks)"
    )


if __name__ == "__main__":
    main()
