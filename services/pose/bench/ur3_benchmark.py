"""The paper's UR3 experiment, simulated: both methods (and the ablation) on the same frames.

    .venv/bin/python services/pose/bench/ur3_benchmark.py            # report seeds, plots
    .venv/bin/python services/pose/bench/ur3_benchmark.py --seeds 1 2 3   # the tuning seeds

Prints the RMSD table (per seed, mean ± sd) and draws Fig. 8-style plots of the first seed.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from hyperpalm_pose.estimator import PoseEstimator
from hyperpalm_pose.paper import PaperEstimator
from hyperpalm_pose.robust import RobustEstimator, RobustOptions
from hyperpalm_pose.sim.ur3 import AXES, Experiment, Track, run_tracks, scores
from hyperpalm_schemas.rotations import matrix_to_rotvec

TUNE_SEEDS = (1, 2, 3)
"""Seeds set aside for tuning (the settings were chosen on seed 1); the report uses others."""
REPORT_SEEDS = (11, 12, 13, 14, 15)

OFF = {
    "palm_cloud": False,
    "tls": False,
    "ray_plane": False,
    "procrustes": False,
    "reject_outliers": False,
    "one_euro": False,
}
STEPS = ["palm_cloud", "tls", "ray_plane", "procrustes", "reject_outliers", "one_euro"]
LABELS = {
    "paper": "paper (as published)",
    "A": "A: patch-median palm depths, palm centre, background band; OLS plane on 21 windows",
    "palm_cloud": "B: + palm-only points (inside wrist/knuckle outline)",
    "tls": "C: + total least squares, Tukey reweighting",
    "ray_plane": "D: + landmark rays cut with the palm mid-plane",
    "procrustes": "E: + in-plane angle from 2-D Procrustes to the track's palm",
    "reject_outliers": "F: + drop the worst palm landmark if > 7 mm off",
    "one_euro": "G: + One Euro filter on rotation = robust",
}


def estimators(ablation: bool) -> dict[str, Callable[[], PoseEstimator]]:
    out: dict[str, Callable[[], PoseEstimator]] = {"paper": PaperEstimator}
    if not ablation:
        out["robust"] = RobustEstimator
        return out
    flags = dict(OFF)
    out["A"] = lambda f=dict(flags): RobustEstimator(RobustOptions(**f))  # type: ignore[misc]
    for step in STEPS:
        flags[step] = True
        out[step] = lambda f=dict(flags): RobustEstimator(RobustOptions(**f))  # type: ignore[misc]
    return out


def plot(tracks: dict[str, list[Track]], path: Path) -> None:
    """One panel per axis: the commanded motion and each method's estimate of it (Fig. 8)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 3, figsize=(14, 7), sharex=True)
    styles = {
        "truth": ("k", "-", 2.0),
        "paper": ("tab:red", "-", 1.0),
        "robust": ("tab:blue", "-", 1.0),
    }
    for i, ax in enumerate(axs.ravel()):
        axis = AXES[i]
        for name in ("paper", "robust"):
            tr = next(t for t in tracks[name] if t.axis == axis)
            dp_est, dp_gt, dr_est, dr_gt = tr.relative()
            if i < 3:
                est, gt, unit = 1000 * dp_est[:, i], 1000 * dp_gt[:, i], "mm"
            else:
                est = np.array([np.degrees(matrix_to_rotvec(r))[i - 3] for r in dr_est])
                gt = np.array([np.degrees(matrix_to_rotvec(r))[i - 3] for r in dr_gt])
                unit = "deg"
            if name == "paper":
                c, ls, lw = styles["truth"]
                ax.plot(tr.t_s, gt, color=c, ls=ls, lw=lw, label="UR3 (truth)")
            c, ls, lw = styles[name]
            ax.plot(tr.t_s, est, color=c, ls=ls, lw=lw, label=name)
        ax.set_title(f"{axis} ({unit})")
        ax.grid(alpha=0.3)
        if i >= 3:
            ax.set_xlabel("time (s)")
    axs[0, 0].legend(loc="lower left", fontsize=8)
    fig.suptitle("Simulated UR3 trajectories: relative motion, camera frame")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    print(f"plot: {path}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=list(REPORT_SEEDS))
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--ablation", action="store_true", help="also run every ablation step")
    ap.add_argument("--plot", type=Path, default=Path(__file__).parent / "plots" / "ur3_fig8.png")
    ap.add_argument("--json", type=Path, help="also write the per-seed scores here")
    ap.add_argument("--merge", type=Path, nargs="+", help="print the table of earlier --json runs")
    args = ap.parse_args()
    if args.merge:
        runs = [json.loads(p.read_text()) for p in args.merge]
        merged = {k: [s for r in runs for s in r["scores"][k]] for k in runs[0]["scores"]}
        report(merged, [s for r in runs for s in r["seeds"]], runs[0]["fps"])
        return
    e = Experiment(fps=args.fps)
    makers = estimators(args.ablation)
    per_seed: dict[str, list[dict[str, float]]] = {name: [] for name in makers}
    for n, seed in enumerate(args.seeds):
        started = time.time()
        tracks = run_tracks(makers, e, seed)
        for name in makers:
            per_seed[name].append(scores(tracks[name]))
        line = "  ".join(
            f"{name} {s[-1]['linear_mm']:.2f} mm {s[-1]['angular_deg']:.2f}°"
            for name, s in per_seed.items()
            if name in ("paper", "robust", "one_euro")
        )
        print(f"seed {seed}: {line}   ({time.time() - started:.0f} s)", flush=True)
        if n == 0:
            args.plot.parent.mkdir(parents=True, exist_ok=True)
            robust = tracks["robust"] if "robust" in tracks else tracks["one_euro"]
            plot({"paper": tracks["paper"], "robust": robust}, args.plot)
    if args.json:
        args.json.write_text(json.dumps({"seeds": args.seeds, "fps": args.fps, "scores": per_seed}))
    report(per_seed, args.seeds, args.fps)


def report(per_seed: dict[str, list[dict[str, float]]], seeds: list[int], fps: float) -> None:
    """The markdown table: mean ± sd over seeds, per-axis means, and the goal check."""
    print(f"\nseeds {seeds}, {fps:g} fps; RMSD of motion since the static hold")
    print("| method | linear RMSD mm | angular RMSD ° | " + " | ".join(AXES) + " | missing |")
    print("|---|---|---|" + "---|" * len(AXES) + "---|")
    for name, s in per_seed.items():
        lin = np.array([x["linear_mm"] for x in s])
        ang = np.array([x["angular_deg"] for x in s])
        axes = " | ".join(f"{np.mean([x[a] for x in s]):.2f}" for a in AXES)
        label = LABELS.get(name, name)
        print(
            f"| {label} | {lin.mean():.2f} ± {lin.std():.2f} | {ang.mean():.2f} ± {ang.std():.2f}"
            f" | {axes} | {int(sum(x['missing'] for x in s))} |"
        )
    best = "robust" if "robust" in per_seed else "one_euro"
    lin_p = np.mean([x["linear_mm"] for x in per_seed["paper"]])
    ang_p = np.mean([x["angular_deg"] for x in per_seed["paper"]])
    lin_r = np.mean([x["linear_mm"] for x in per_seed[best]])
    ang_r = np.mean([x["angular_deg"] for x in per_seed[best]])
    print(f"\nrobust vs paper: linear {lin_p / lin_r:.1f}x, angular {ang_p / ang_r:.1f}x better")
    ok = lin_r <= 4.0 and ang_r <= 1.5 and lin_p / lin_r >= 2 and ang_p / ang_r >= 2
    print(f"goals (<= 4 mm, <= 1.5°, >= 2x paper): {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main()
