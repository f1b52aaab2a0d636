"""Wall time of ``make test`` on an idle 2-core machine, modelled from the CPU times a run measured.

Run after ``make test`` (in the same checkout)::

    .venv/bin/python benchmarks/ci_model.py [--label "fresh clone"] [--root CHECKOUT]

It reads what ``make test`` records in ``build/test-logs/`` (wall time and, from bash's ``times``, the
user + system CPU time of the set-up and of each of the four pytest runs, with the load average at the
end) and what ``tests/test_book.py`` records in ``build/quick/executions.json`` (wall and CPU time of each
notebook execution), and writes ``benchmarks/results_ci.json``.

On a shared machine the wall times are inflated by the other users; CPU times are not (much).  The
model of an idle machine with two cores:

* set-up: its measured wall time (two pip processes side by side, then the bytecode warm-up, with the downloads of
  the packages not in the machine's local index; the load of a shared machine only slows it, so the
  measurement bounds the idle machine's time from above);
* the four runs, started together after set-up: at least half their total CPU time (two cores, never
  idle: the two lowest-priority runs fill every gap), and at least the pipeline's own critical path -- its
  notebook executions on two workers, longest first (the makespan of their measured CPU times), then
  the rest of its CPU time (the book build, the browser check, the runner tests) on one core.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import heapq
import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = Path(__file__).resolve().parent / "results_ci.json"
RUNS = ("pipeline", "unit", "unit-Sandybridge", "unit-Nehalem")
CORES = 2


def _seconds(text: str) -> float:
    m = re.fullmatch(r"(\d+)m([\d.]+)s", text)
    if not m:
        raise ValueError(f"not a bash times value: {text!r}")
    return 60 * int(m.group(1)) + float(m.group(2))


def children_cpu(path: Path) -> float:
    """User + system CPU time of the children, from the second line of bash's ``times``."""
    user, sys_ = path.read_text().split("\n")[1].split()
    return round(_seconds(user) + _seconds(sys_), 1)


def _commit(root: Path) -> str:
    import subprocess

    proc = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True)
    return proc.stdout.strip()


def makespan(durations: list[float], workers: int) -> float:
    """Longest-first list schedule of ``durations`` on ``workers`` (what cfs_book.runner does)."""
    loads = [0.0] * workers
    heapq.heapify(loads)
    for d in sorted(durations, reverse=True):
        heapq.heappush(loads, heapq.heappop(loads) + d)
    return max(loads)


def model(label: str = "", root: Path = ROOT) -> dict:
    """The measured times and the idle-machine model (see the module docstring) of the run in ``root``."""
    logs = Path(root) / "build" / "test-logs"
    executions = Path(root) / "build" / "quick" / "executions.json"
    runs = {}
    for name in RUNS:
        runs[name] = {"cpu_s": children_cpu(logs / f"{name}.times"),
                      "wall_s_measured": int((logs / f"{name}.wall").read_text())}
    setup_cpu = children_cpu(logs / "setup.times")
    setup_wall = int((logs / "setup.wall").read_text())
    ex = json.loads(executions.read_text())
    nb_cpu = [e["cpu_seconds"] for e in ex if e["status"] == "executed"]
    if len(nb_cpu) != len(ex) or any(c is None for c in nb_cpu):
        raise ValueError("every notebook must have been executed in this run, with its CPU time")
    pool = makespan(nb_cpu, CORES)
    rest = runs["pipeline"]["cpu_s"] - sum(nb_cpu)
    total = sum(r["cpu_s"] for r in runs.values())
    phase = max(total / CORES, pool + rest, max(r["cpu_s"] for r in runs.values()))
    return {
        "what": "make test from a fresh clone: measured CPU times, and the wall time they give on an idle 2-core "
                "machine (model: benchmarks/ci_model.py docstring)",
        "label": label,
        "commit": _commit(Path(root)),
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "measured": {
            "setup": {"cpu_s": setup_cpu, "wall_s": setup_wall},
            "runs": runs,
            "runs_wall_s": int((logs / "runs.wall").read_text()),
            "load_average_at_start_of_runs": (logs / "loadavg-start").read_text().split(),
            "load_average_at_end": (logs / "loadavg").read_text().split(),
            "notebook_executions": {e["name"]: {"cpu_s": e["cpu_seconds"], "wall_s": e["seconds"]} for e in ex},
            "notebook_cpu_s": round(sum(nb_cpu), 1),
            "pipeline_other_cpu_s": round(rest, 1),
        },
        "idle_2_cores_model": {
            "setup_s": setup_wall,
            "runs_total_cpu_s": round(total, 1),
            "runs_half_total_cpu_s": round(total / CORES, 1),
            "pipeline_critical_path_s": round(pool + rest, 1),
            "notebook_pool_makespan_s": round(pool, 1),
            "runs_s": round(phase, 1),
            "make_test_s": round(setup_wall + phase, 1),
            "goal_s": 540,
        },
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--label", default="", help="what was measured (e.g. 'fresh clone, shared machine')")
    ap.add_argument("--root", type=Path, default=ROOT, help="the checkout that ran make test (default: this one)")
    args = ap.parse_args()
    result = model(args.label, args.root)
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    m = result["idle_2_cores_model"]
    print(f"idle 2-core model: set-up {m['setup_s']} s + runs {m['runs_s']} s = {m['make_test_s']} s "
          f"(goal {m['goal_s']} s); written to {OUT}")


if __name__ == "__main__":
    main()
