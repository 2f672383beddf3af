"""The hint rate over a folder of corpus cases (each a submission plus expect.toml, as tests/corpus).

    PYTHONPATH=. .venv/bin/python benchmarks/hint_rate.py tests/corpus_heldout [--assignment exercise4]

Prints, per case, the expected hint task's hint id against the acceptable ones, then the rates: the
share of cases whose ``hint_task`` gets an acceptable hint (a case with no acceptable hint counts as a
miss), the share of all failing tasks with any hint, and the passing tasks that got a hint (must be 0).
"""

from __future__ import annotations

import argparse
import tomllib
from pathlib import Path

from grader.assignment import find_assignment, load_assignment
from grader.grade import Grader


def main() -> None:
    """Grade every case once and print the rates."""
    parser = argparse.ArgumentParser()
    parser.add_argument("folder", type=Path)
    parser.add_argument("--assignment", default="exercise4")
    args = parser.parse_args()
    grader = Grader(load_assignment(find_assignment(args.assignment)))
    cases = sorted(d for d in args.folder.iterdir() if (d / "expect.toml").is_file())
    hit = targeted = failing = hinted = 0
    wrong_passes: list[str] = []
    verdicts: list[str] = []
    for case in cases:
        exp = tomllib.loads((case / "expect.toml").read_text(encoding="utf-8"))
        zips = sorted(case.glob("*.zip"))
        tasks = {t["id"]: t for t in grader.grade_paths(zips or [case]).to_json()["tasks"]}
        for tid in exp.get("fail", []):
            if tasks[tid]["passed"]:
                verdicts.append(f"{case.name}: {tid} passed, expected to fail")
        for tid in exp.get("pass", []):
            if not tasks[tid]["passed"]:
                verdicts.append(f"{case.name}: {tid} failed, expected to pass")
        for t in tasks.values():
            if t["passed"] and t["hint"]:
                wrong_passes.append(f"{case.name}: {t['id']}")
            if not t["passed"] and t.get("state") != "not_attempted":
                failing += 1
                hinted += bool(t["hint"])
        if not exp.get("fail"):
            continue
        targeted += 1
        task = exp.get("hint_task", exp["fail"][0])
        acceptable = exp.get("hint", [])
        acceptable = [acceptable] if isinstance(acceptable, str) else acceptable
        got = tasks[task]["hint"]["id"] if tasks[task]["hint"] else None
        ok = got in acceptable
        hit += ok
        print(f"{'ok  ' if ok else 'MISS'} {case.name}: {task} got {got}, acceptable {acceptable or 'none'}")
    print(f"\ncases {len(cases)}, mistakes {targeted}")
    print(f"hint_task with a correct specific hint: {hit}/{targeted} = {hit / max(targeted, 1):.0%}")
    print(f"failing tasks (not_attempted aside) with any hint: {hinted}/{failing} = {hinted / max(failing, 1):.0%}")
    print(f"passing tasks with a hint: {len(wrong_passes)} {wrong_passes}")
    print(f"verdicts unlike the expectation: {len(verdicts)}")
    for line in verdicts:
        print("  " + line)


if __name__ == "__main__":
    main()
