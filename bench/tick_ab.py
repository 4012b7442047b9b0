"""Per-tick CPU of each service, a baseline checkout against this one, interleaved in one run.

    git worktree add --detach /tmp/hp-base main     # or any commit to compare against
    nice -n 10 python bench/tick_ab.py --baseline /tmp/hp-base [--rounds 5]

Each round runs ``tick_cost`` once per service and side, in a fresh process, alternating which
side goes first, with PYTHONPATH set to that side's packages (the venv is this checkout's, so
both sides run on the same interpreter and libraries). Prints, per service, the median over
rounds of the per-tick median and p99 CPU time, the % of one core at the service's rate, and
the candidate / baseline ratio.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve()
TICK_COST = HERE.with_name("tick_cost.py")
DEFAULT_SERVICES = "gait,servo_bridge,servo_bridge_dry,camera,pose"


def package_roots(tree: Path) -> list[str]:
    """The folders of ``tree`` that hold a ``hyperpalm_*`` package (one per distribution)."""
    roots = {p.parent for p in tree.glob("*/hyperpalm_*") if p.is_dir()}
    roots |= {p.parent for p in tree.glob("*/*/hyperpalm_*") if p.is_dir()}
    return sorted(str(r) for r in roots if "tools" not in r.parts[len(tree.parts) :])


def run_side(tree: Path, service: str, ticks: int) -> dict[str, Any]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(package_roots(tree))}
    out = subprocess.run(
        [sys.executable, str(TICK_COST), "--services", service, "--ticks", str(ticks), "--json"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    result: dict[str, Any] = json.loads(out.strip().splitlines()[-1])
    return result


def compare(
    baseline: Path, candidate: Path, services: list[str], ticks: int, rounds: int
) -> list[dict[str, Any]]:
    runs: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for r in range(rounds):
        for service in services:
            sides = [("baseline", baseline), ("candidate", candidate)]
            for side, tree in sides if r % 2 == 0 else sides[::-1]:
                runs.setdefault((service, side), []).append(run_side(tree, service, ticks))
                print(".", end="", file=sys.stderr, flush=True)
    print(file=sys.stderr)
    rows = []
    for service in services:
        row: dict[str, Any] = {"service": service}
        for side in ("baseline", "candidate"):
            got = runs[(service, side)]
            for stat in ("median_us", "p99_us", "core_percent"):
                row[f"{side}_{stat}"] = statistics.median(g[stat] for g in got)
            row[f"{side}_check"] = got[-1]["check"]
            row["rate_hz"] = got[-1]["rate_hz"]
        for stat in ("median_us", "p99_us"):
            row[f"ratio_{stat}"] = row[f"candidate_{stat}"] / row[f"baseline_{stat}"]
        rows.append(row)
    return rows


def render(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| service | rate | baseline median / p99 (µs) | candidate median / p99 (µs) | "
        "ratio median / p99 | % of a core, baseline → candidate |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['service']} | {r['rate_hz']:.0f} Hz "
            f"| {r['baseline_median_us']:.0f} / {r['baseline_p99_us']:.0f} "
            f"| {r['candidate_median_us']:.0f} / {r['candidate_p99_us']:.0f} "
            f"| {r['ratio_median_us']:.2f} / {r['ratio_p99_us']:.2f} "
            f"| {r['baseline_core_percent']:.1f} → {r['candidate_core_percent']:.1f} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("--baseline", type=Path, required=True, help="a checkout to compare against")
    p.add_argument("--candidate", type=Path, default=HERE.parents[1], help="default: this one")
    p.add_argument("--services", default=DEFAULT_SERVICES)
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--json", type=Path, help="also write the rows here")
    args = p.parse_args(argv)
    rows = compare(
        args.baseline.resolve(),
        args.candidate.resolve(),
        args.services.split(","),
        args.ticks,
        args.rounds,
    )
    print(render(rows))
    for r in rows:
        print(f"  {r['service']}: baseline {r['baseline_check']}; candidate {r['candidate_check']}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
