"""The paper's UR3 experiment, simulated: one-axis trajectories, rendered frames, RMSD scores."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from hyperpalm_hand_model import hand_shape
from hyperpalm_pose.estimator import PoseEstimator
from hyperpalm_pose.geometry import F64, R_REF
from hyperpalm_pose.sim.render import D435, LandmarkNoise, SensorModel, render_depth
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import axis_rotation, geodesic_deg

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class Experiment:
    """How the simulated arm moves the hand."""

    fps: float = 30.0
    hold_s: float = 1.0
    leg_s: float = 1.2
    linear_m: float = 0.15
    angular_deg: float = 30.0
    axes: tuple[str, ...] = AXES
    sensor: SensorModel = field(default_factory=SensorModel)
    camera: Intrinsics = D435


@dataclass(frozen=True)
class Frame:
    """One rendered frame and its ground truth."""

    t_s: float
    landmarks_px: F64
    depth_m: np.ndarray
    position: F64
    rotation: F64


def motion_profile(e: Experiment) -> F64:
    """s(t): hold at 0, then 0 → +1 → -1 → 0 with smooth (cosine) legs, like movel blends."""
    hold = np.zeros(int(e.hold_s * e.fps))
    n = int(e.leg_s * e.fps)

    def ramp(m: int) -> F64:
        return 0.5 - 0.5 * np.cos(np.linspace(0.0, np.pi, m + 1)[1:])

    return np.concatenate([hold, ramp(n), 1.0 - 2.0 * ramp(2 * n), ramp(n) - 1.0])


def trajectory(axis: str, e: Experiment, seed: int) -> Iterator[Frame]:
    """Frames of one axis's trajectory for the hand, size and base pose drawn from ``seed``."""
    rng = np.random.default_rng(seed)
    scale = rng.uniform(0.9, 1.1)
    base_pos = np.array(
        [rng.uniform(-0.05, 0.05), rng.uniform(-0.04, 0.04), rng.uniform(0.55, 0.62)]
    )
    tilt = np.radians(rng.uniform(-12, 12, 3))
    base_rot = (
        axis_rotation(2, tilt[2]) @ axis_rotation(1, tilt[1]) @ axis_rotation(0, tilt[0]) @ R_REF
    )
    phase = rng.uniform(0, 2 * np.pi, 5)
    period = rng.uniform(3.0, 6.0, 5)
    noise = LandmarkNoise(e.sensor, rng)
    i = AXES.index(axis)
    for n, s in enumerate(motion_profile(e)):
        t = n / e.fps
        pos, rot = base_pos.copy(), base_rot
        if i < 3:
            pos[i] += e.linear_m * s
        else:
            rot = axis_rotation(i - 3, np.radians(e.angular_deg * s)) @ base_rot
        wave = np.sin(2 * np.pi * t / period + phase)
        shape = hand_shape(scale, flex_deg=10.0 + 8.0 * wave[:4], thumb_flex_deg=6.0 * wave[4])
        depth = render_depth(shape, rot, pos, e.camera, e.sensor, rng)
        joints = shape.landmarks @ rot.T + pos
        uv = noise.apply(e.camera.project(joints), scale_px=0.6 / pos[2])
        yield Frame(t, uv, depth, pos, rot)


@dataclass
class Track:
    """Estimated and true poses along one trajectory."""

    axis: str
    t_s: list[float] = field(default_factory=list)
    est_pos: list[F64] = field(default_factory=list)
    est_rot: list[F64] = field(default_factory=list)
    gt_pos: list[F64] = field(default_factory=list)
    gt_rot: list[F64] = field(default_factory=list)
    missing: int = 0
    hold_frames: int = 0

    def relative(self) -> tuple[F64, F64, list[F64], list[F64]]:
        """Motion since the static hold (its mean pose), estimated and true."""
        h = max(1, self.hold_frames)
        ep, gp = np.array(self.est_pos), np.array(self.gt_pos)
        dp_est = ep - ep[:h].mean(axis=0)
        dp_gt = gp - gp[:h].mean(axis=0)
        r0 = chordal_mean(self.est_rot[:h])
        g0 = self.gt_rot[0]
        dr_est = [r @ r0.T for r in self.est_rot]
        dr_gt = [g @ g0.T for g in self.gt_rot]
        return dp_est, dp_gt, dr_est, dr_gt

    def linear_rmsd_mm(self) -> float:
        dp_est, dp_gt, _, _ = self.relative()
        return float(1000 * np.sqrt(np.mean(np.sum((dp_est - dp_gt) ** 2, axis=1))))

    def angular_rmsd_deg(self) -> float:
        _, _, dr_est, dr_gt = self.relative()
        return float(
            np.sqrt(np.mean([geodesic_deg(a, b) ** 2 for a, b in zip(dr_est, dr_gt, strict=True)]))
        )


def chordal_mean(rots: list[F64]) -> F64:
    u, _, vt = np.linalg.svd(np.sum(rots, axis=0))
    return u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ vt))]) @ vt


def run_tracks(
    estimators: dict[str, Callable[[], PoseEstimator]], e: Experiment, seed: int
) -> dict[str, list[Track]]:
    """Run every estimator on the same frames of every axis (a fresh track per axis)."""
    out: dict[str, list[Track]] = {name: [] for name in estimators}
    for j, axis in enumerate(e.axes):
        ests = {name: make() for name, make in estimators.items()}
        tracks = {name: Track(axis, hold_frames=int(e.hold_s * e.fps)) for name in estimators}
        for fr in trajectory(axis, e, seed * 100 + j):
            for name, est in ests.items():
                res = est.estimate(fr.landmarks_px, fr.depth_m, e.camera, stamp_s=fr.t_s)
                tr = tracks[name]
                if res is None:  # hold the last pose: a missing frame still counts as error
                    tr.missing += 1
                    if not tr.est_pos:
                        continue
                    pos, rot = tr.est_pos[-1], tr.est_rot[-1]
                else:
                    pos, rot = res.position_m, res.rotation
                tr.t_s.append(fr.t_s)
                tr.est_pos.append(pos)
                tr.est_rot.append(rot)
                tr.gt_pos.append(fr.position)
                tr.gt_rot.append(fr.rotation)
        for name in estimators:
            out[name].append(tracks[name])
    return out


def scores(tracks: list[Track]) -> dict[str, float]:
    """Linear RMSD over the linear-axis runs, angular RMSD over the rotation runs, per axis too."""
    lin = [tr for tr in tracks if tr.axis in AXES[:3]]
    ang = [tr for tr in tracks if tr.axis in AXES[3:]]
    res: dict[str, float] = {}
    for tr in lin:
        res[tr.axis] = tr.linear_rmsd_mm()
    for tr in ang:
        res[tr.axis] = tr.angular_rmsd_deg()
    if lin:
        res["linear_mm"] = float(np.sqrt(np.mean([tr.linear_rmsd_mm() ** 2 for tr in lin])))
    if ang:
        res["angular_deg"] = float(np.sqrt(np.mean([tr.angular_rmsd_deg() ** 2 for tr in ang])))
    res["missing"] = float(sum(tr.missing for tr in tracks))
    return res
