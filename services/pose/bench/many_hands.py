"""The UR3 experiment over hundreds of real hand shapes: paper, robust and the no-depth path.

    .venv/bin/python services/pose/bench/many_hands.py --split held-out --n 180 --seed 2
    .venv/bin/python services/pose/bench/many_hands.py --split tune --n 60 --seed 1
    .venv/bin/python services/pose/bench/many_hands.py --split tune --n 12 --seed 1 \
        --gestures Two,Three --axes roll,pitch,yaw    # a quick look at curled hands

One photographed hand per trajectory (``sim/many_hands.py``), the axes in turn. Prints, per
method: RMSD over all trajectories (linear mm over x/y/z runs, angular deg over the rotation
runs), the worst trajectory, the worst frame among those with a drivable quality (>= 0.5), the
share of drivable frames, and the same split by the hand's gesture.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import numpy as np

from hyperpalm_pose.paper import PaperEstimator
from hyperpalm_pose.robust import RobustEstimator
from hyperpalm_pose.sim.many_hands import Makers, ManyHands, Run, cases, run_case, summary
from hyperpalm_pose.sim.real_hands import split
from hyperpalm_pose.sim.ur3 import AXES

MAKERS: Makers = {
    "paper": (PaperEstimator, "centroid", True),
    "robust": (RobustEstimator, "palm", True),
    "robust, no depth": (RobustEstimator, "palm", False),
}
COLUMNS = (
    ("linear_mm", "linear RMSD mm"),
    ("angular_deg", "angular RMSD °"),
    ("worst_linear_mm", "worst linear traj. mm"),
    ("worst_angular_deg", "worst angular traj. °"),
    ("worst_frame_mm", "worst drivable frame mm"),
    ("worst_frame_deg", "worst drivable frame °"),
    ("drivable", "drivable frames"),
)


def table(runs: dict[str, list[Run]]) -> str:
    head = "| method | " + " | ".join(label for _, label in COLUMNS) + " |"
    lines = [head, "|---" * (len(COLUMNS) + 1) + "|"]
    for name, rs in runs.items():
        s = summary(rs)
        cells = [f"{100 * s[k]:.0f} %" if k == "drivable" else f"{s[k]:.2f}" for k, _ in COLUMNS]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("tune", "held-out"), default="held-out")
    ap.add_argument("--n", type=int, default=180, help="trajectories (one hand each)")
    ap.add_argument("--seed", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write per-trajectory figures here")
    ap.add_argument("--gestures", help="only hands showing these (comma-separated, e.g. Two,One)")
    ap.add_argument("--axes", help="only these axes in turn (comma-separated, e.g. roll,pitch)")
    args = ap.parse_args()
    hands = split(held_out=args.split == "held-out")
    if args.gestures:
        hands = [h for h in hands if h.gesture in args.gestures.split(",")]
    e = ManyHands()
    runs: dict[str, list[Run]] = {name: [] for name in MAKERS}
    rows: list[dict[str, Any]] = []
    started = time.time()
    axes = tuple(args.axes.split(",")) if args.axes else AXES
    for i, case in enumerate(cases(hands, args.n, args.seed, axes)):
        out = run_case(MAKERS, case, e)
        row = {"axis": case.axis, "photo": case.hand.photo, "gesture": case.hand.gesture}
        for name, run in out.items():
            runs[name].append(run)
            row[name] = [run.rmsd(), *run.worst_drivable()]
        rows.append(row)
        if (i + 1) % 12 == 0:
            print(f"{i + 1}/{args.n} trajectories, {time.time() - started:.0f} s", flush=True)
    hand_count = len({r["photo"] for r in rows})
    print(
        f"\n{args.split} split: {args.n} trajectories, {hand_count} hands "
        f"(of {len(hands)}), seed {args.seed}, {time.time() - started:.0f} s\n"
    )
    print(table(runs))
    for gesture in sorted({r["gesture"] for r in rows}):
        idx = [i for i, r in enumerate(rows) if r["gesture"] == gesture]
        print(f"\nhands showing {gesture} ({len(idx)} trajectories)")
        print(table({name: [rs[i] for i in idx] for name, rs in runs.items()}))
    for name in MAKERS:
        worst = max(rows, key=lambda r: r[name][0] if r["axis"] in "xyz" else 0.0)
        print(f"\n{name}: worst linear trajectory {worst}")
    if args.json:
        args.json.write_text(json.dumps({"args": vars(args) | {"json": None}, "rows": rows}))
    med = {name: float(np.median([r[name][0] for r in rows])) for name in MAKERS}
    print(f"\nmedian trajectory RMSD: {med}")


if __name__ == "__main__":
    main()
