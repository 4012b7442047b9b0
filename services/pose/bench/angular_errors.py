"""Where the robust estimator's angular error comes from, on the many-hands rotation runs.

    .venv/bin/python services/pose/bench/angular_errors.py --split tune --n 36 --seed 1

Per frame, the error of the motion since the hold (as ``sim/many_hands``: est · est_hold⁻¹
against true · true_hold⁻¹) as a rotation vector in the true hand axes: x and y tilt the palm
normal (roll/pitch about the palm), z turns about the normal (yaw about the palm). Each
trajectory's error is split into its mean (a constant offset), a slow part (a 15-frame moving
average less the mean: gain and lag errors that follow the motion) and the jitter (the rest);
mean squares add up to the total. Frames are split by the branch that made them: trusted
frames with a shape fit (blended), trusted with none (depth plane only), untrusted with a
shape fit (the fit alone) and untrusted without (carried). The same split for the two
ingredients alone (the depth plane's rotation and the shape fit's) says which to trust more.
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hyperpalm_pose.geometry import F64
from hyperpalm_pose.robust import RobustEstimator
from hyperpalm_pose.shapefit import ShapeFit
from hyperpalm_pose.sim.many_hands import ManyHands, cases, frames
from hyperpalm_pose.sim.real_hands import split
from hyperpalm_pose.sim.ur3 import chordal_mean
from hyperpalm_schemas.rotations import matrix_to_rotvec

BRANCHES = ("blended", "plane only", "shape fit only", "carried")
SMOOTH_FRAMES = 15


class _Probe(RobustEstimator):
    """The robust estimator, keeping each frame's depth-plane rotation and shape fit."""

    def __init__(self) -> None:
        super().__init__()
        self.plane_rot: F64 | None = None
        self.fit: ShapeFit | None = None

    def _rigid_fit(self, pts: F64, n: F64, world_m: F64 | None) -> Any:
        out = super()._rigid_fit(pts, n, world_m)
        self.plane_rot = out[0]
        return out

    def _shape_fit(self, *args: Any) -> ShapeFit | None:
        self.fit = super()._shape_fit(*args)
        return self.fit


@dataclass
class Traj:
    axis: str
    gesture: str
    hold: int
    est: list[F64] = field(default_factory=list)
    plane: list[F64] = field(default_factory=list)
    shape: list[F64] = field(default_factory=list)
    gt: list[F64] = field(default_factory=list)
    branch: list[int] = field(default_factory=list)
    raw_fit: list[F64] = field(default_factory=list)
    bias: list[F64] = field(default_factory=list)
    shape_deg: list[float] = field(default_factory=list)


def errors(rots: list[F64], gt: list[F64], hold: int) -> F64:
    """(frames, 3) error rotation vectors in the true hand axes, degrees."""
    r0, g0 = chordal_mean(rots[:hold]), chordal_mean(gt[:hold])
    out = []
    for r, g in zip(rots, gt, strict=True):
        e = (r @ r0.T) @ (g @ g0.T).T
        out.append(g.T @ matrix_to_rotvec(e))
    return np.degrees(np.array(out))


def decompose(err: F64) -> tuple[F64, F64, F64]:
    """Per axis: mean square of the constant, the slow part and the jitter."""
    mean = err.mean(axis=0)
    k = np.ones(SMOOTH_FRAMES) / SMOOTH_FRAMES
    pad = SMOOTH_FRAMES // 2
    ext = np.pad(err, ((pad, pad), (0, 0)), mode="edge")
    smooth = np.stack([np.convolve(ext[:, i], k, mode="valid") for i in range(3)], axis=1)
    return mean**2, ((smooth - mean) ** 2).mean(axis=0), ((err - smooth) ** 2).mean(axis=0)


def run(case: Any, e: ManyHands) -> Traj:
    est = _Probe()
    tr = Traj(case.axis, case.hand.gesture, int(e.hold_s * e.fps))
    for fr in frames(case, e):
        est.plane_rot, est.fit = None, None
        res = est.estimate(fr.landmarks_px, fr.depth_m, e.camera, world_m=fr.world_m,
                           stamp_s=fr.t_s)  # fmt: skip
        assert res is not None
        trusted = res.quality > 0.3
        has_fit = est.fit is not None
        tr.branch.append(
            BRANCHES.index(
                ("blended" if has_fit else "plane only")
                if trusted
                else ("shape fit only" if has_fit else "carried")
            )
        )
        tr.est.append(res.rotation)
        last_plane = tr.plane[-1] if tr.plane else res.rotation
        plane = est.plane_rot if est.plane_rot is not None else last_plane
        tr.plane.append(plane)
        last_shape = tr.shape[-1] if tr.shape else plane
        tr.shape.append(est.fit.rotation @ est._bias() if est.fit is not None else last_shape)
        tr.gt.append(fr.rotation)
        tr.raw_fit.append(est.fit.rotation if est.fit is not None else np.full((3, 3), np.nan))
        tr.bias.append(est._bias().copy())
        tr.shape_deg.append(float(res.details.get("shape_deg", np.nan)))
    return tr


def report(trajs: list[Traj], which: str) -> None:
    errs = [errors(getattr(t, which), t.gt, t.hold) for t in trajs]
    rmsd = [float(np.sqrt(np.mean(np.sum(x**2, axis=1)))) for x in errs]
    print(f"\n## {which}: mean angular RMSD {np.sqrt(np.mean(np.square(rmsd))):.2f}°")
    parts = np.array([decompose(x) for x in errs])  # (traj, 3 parts, 3 axes)
    ms = parts.mean(axis=0)
    print("mean square (deg²) | palm x (tilt) | palm y (tilt) | about normal | sum")
    for name, row in zip(("constant", "slow", "jitter"), ms, strict=True):
        print(f"{name:10s} | {row[0]:6.2f} | {row[1]:6.2f} | {row[2]:6.2f} | {row.sum():6.2f}")
    tot = ms.sum(axis=0)
    print(f"{'total':10s} | {tot[0]:6.2f} | {tot[1]:6.2f} | {tot[2]:6.2f} | {tot.sum():6.2f}")
    br = np.concatenate([np.array(t.branch) for t in trajs])
    sq = np.concatenate([np.sum(x**2, axis=1) for x in errs])
    print("branch | share of frames | RMS error ° | share of the squared error")
    for i, name in enumerate(BRANCHES):
        m = br == i
        if m.any():
            print(
                f"{name:14s} | {100 * m.mean():5.1f} % | {np.sqrt(sq[m].mean()):5.2f} | "
                f"{100 * sq[m].sum() / sq.sum():5.1f} %"
            )
    by_axis: dict[str, list[float]] = {}
    by_gesture: dict[str, list[float]] = {}
    for t, r in zip(trajs, rmsd, strict=True):
        by_axis.setdefault(t.axis, []).append(r)
        by_gesture.setdefault(t.gesture, []).append(r)
    for label, groups in (("trajectory axis", by_axis), ("gesture", by_gesture)):
        cells = ", ".join(
            f"{k} {np.sqrt(np.mean(np.square(v))):.2f}° ({len(v)})" for k, v in groups.items()
        )
        print(f"by {label}: {cells}")
    worst = int(np.argmax(rmsd))
    print(f"worst trajectory: {rmsd[worst]:.2f}° ({trajs[worst].axis}, {trajs[worst].gesture})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", choices=("tune", "held-out"), default="tune")
    ap.add_argument("--n", type=int, default=36, help="rotation trajectories")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--save", help="also keep every frame's rotations here (.npz)")
    args = ap.parse_args()
    e = ManyHands()
    started = time.time()
    trajs = [
        run(c, e)
        for c in cases(split(args.split == "held-out"), args.n, args.seed, ("roll", "pitch", "yaw"))
    ]
    print(f"{args.split} split, {args.n} rotation trajectories, seed {args.seed}, "
          f"{time.time() - started:.0f} s")  # fmt: skip
    for which in ("est", "plane", "shape"):
        report(trajs, which)
    if args.save:
        keep = ("est", "plane", "shape", "gt", "branch", "raw_fit", "bias", "shape_deg")
        arrays: dict[str, Any] = {k: np.array([getattr(t, k) for t in trajs]) for k in keep}
        arrays["axis"] = np.array([t.axis for t in trajs])
        arrays["gesture"] = np.array([t.gesture for t in trajs])
        np.savez(args.save, **arrays)


if __name__ == "__main__":
    main()
