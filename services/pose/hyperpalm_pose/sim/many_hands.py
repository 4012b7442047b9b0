"""The UR3 experiment over many real hand shapes: one photographed hand per trajectory.

Each trajectory draws a hand from ``real_hands`` (any digit's shape), a true size, a random
viewpoint, finger flexion and the sensor errors, and moves it along one axis as in ``ur3``.
Scores are per trajectory (RMSD) and per frame (the worst error among frames whose quality
would let the modes service drive).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np

from hyperpalm_pose.estimator import PoseEstimator
from hyperpalm_pose.geometry import F64, R_REF
from hyperpalm_pose.sim.real_hands import RealHand, flexed, surface
from hyperpalm_pose.sim.render import D435, LandmarkNoise, SensorModel, render_depth
from hyperpalm_pose.sim.ur3 import AXES, chordal_mean, motion_profile
from hyperpalm_pose.sim.ur3 import Experiment as Ur3Experiment
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import axis_rotation, geodesic_deg, rotvec_to_matrix

DRIVE_QUALITY = 0.5
"""The modes service's default ``min_quality``: frames at or above it can move the robot."""

HARSH = SensorModel(outlier_rate=0.0, landmark_outlier_rate=0.05, outlier_px=(8.0, 40.0))
"""D435 depth errors, landmark jitter and drift, and 5 % of landmarks jumping 8-40 px."""


@dataclass(frozen=True)
class WorldNoise:
    """MediaPipe world landmarks: the hand's shape at the model's own scale, turned with a
    slowly drifting orientation error, plus per-landmark noise."""

    rotation_deg: float = 4.0
    landmark_m: float = 0.003


@dataclass(frozen=True)
class ManyHands:
    """How the trajectories are drawn."""

    fps: float = 30.0
    hold_s: float = 1.0
    leg_s: float = 1.2
    linear_m: float = 0.15
    angular_deg: float = 30.0
    tilt_deg: float = 20.0
    """Base viewpoint: palm towards the camera, tilted up to this about x and y ..."""
    spin_deg: float = 45.0
    """... and turned up to this in the image plane."""
    distance_m: tuple[float, float] = (0.5, 0.65)
    size: tuple[float, float] = (0.85, 1.1)
    """True hand size relative to MediaPipe's world landmarks (people differ; the model does
    not know)."""
    flex_deg: float = 8.0
    sensor: SensorModel = HARSH
    world: WorldNoise = field(default_factory=WorldNoise)
    camera: Intrinsics = D435

    def profile(self) -> F64:
        return motion_profile(
            Ur3Experiment(fps=self.fps, hold_s=self.hold_s, leg_s=self.leg_s)  # same legs
        )


@dataclass(frozen=True)
class Case:
    axis: str
    hand: RealHand
    seed: int


@dataclass(frozen=True)
class Frame:
    t_s: float
    landmarks_px: F64
    depth_m: np.ndarray
    world_m: F64
    palm_centre: F64
    centroid: F64
    """Mean of the 21 true joint centres (what the paper method reports)."""
    rotation: F64


def cases(hands: list[RealHand], n: int, seed: int, axes: tuple[str, ...] = AXES) -> list[Case]:
    """``n`` trajectories, the axes in turn, each with a different hand (drawn by ``seed``)."""
    rng = np.random.default_rng(seed)
    pick = rng.choice(len(hands), size=n, replace=n > len(hands))
    return [Case(axes[i % len(axes)], hands[j], seed * 10_000 + i) for i, j in enumerate(pick)]


def frames(case: Case, e: ManyHands) -> Iterator[Frame]:
    rng = np.random.default_rng(case.seed)
    size = rng.uniform(*e.size)
    base_pos = np.array(
        [rng.uniform(-0.06, 0.06), rng.uniform(-0.05, 0.05), rng.uniform(*e.distance_m)]
    )
    tx, ty = np.radians(rng.uniform(-e.tilt_deg, e.tilt_deg, 2))
    tz = np.radians(rng.uniform(-e.spin_deg, e.spin_deg))
    base_rot = axis_rotation(2, tz) @ axis_rotation(1, ty) @ axis_rotation(0, tx) @ R_REF
    phase = rng.uniform(0, 2 * np.pi, 5)
    period = rng.uniform(3.0, 6.0, 5)
    noise = LandmarkNoise(e.sensor, rng)
    world_err = np.zeros(3)
    i = AXES.index(case.axis)
    for n, s in enumerate(e.profile()):
        t = n / e.fps
        pos, rot = base_pos.copy(), base_rot
        if i < 3:
            pos[i] += e.linear_m * s
        else:
            rot = axis_rotation(i - 3, np.radians(e.angular_deg * s)) @ base_rot
        wave = np.sin(2 * np.pi * t / period + phase)
        shape = flexed(case.hand.landmarks, e.flex_deg * wave[:4], 6.0 * wave[4])
        body = surface(shape, size)
        depth = render_depth(body, rot, pos, e.camera, e.sensor, rng)
        joints = body.landmarks @ rot.T + pos
        uv = noise.apply(e.camera.project(joints), scale_px=0.6 / pos[2])
        sd = np.radians(e.world.rotation_deg)
        world_err = 0.9 * world_err + np.sqrt(1 - 0.81) * sd * rng.standard_normal(3)
        world = shape @ (rotvec_to_matrix(world_err) @ rot).T
        world = world - world.mean(axis=0) + e.world.landmark_m * rng.standard_normal((21, 3))
        yield Frame(t, uv, depth, world, pos, joints.mean(axis=0), rot)


@dataclass
class Run:
    """One method's estimates along one trajectory, with the truth and the quality."""

    case: Case
    hold_frames: int
    est_pos: list[F64] = field(default_factory=list)
    est_rot: list[F64] = field(default_factory=list)
    quality: list[float] = field(default_factory=list)
    gt_pos: list[F64] = field(default_factory=list)
    gt_rot: list[F64] = field(default_factory=list)
    missing: int = 0

    def errors(self) -> tuple[F64, F64]:
        """Per frame: position (mm) and rotation (deg) error of the motion since the hold."""
        h = self.hold_frames
        ep, gp = np.array(self.est_pos), np.array(self.gt_pos)
        dp = (ep - ep[:h].mean(axis=0)) - (gp - gp[:h].mean(axis=0))
        r0, g0 = chordal_mean(self.est_rot[:h]), chordal_mean(self.gt_rot[:h])
        ang = [
            geodesic_deg(r @ r0.T, g @ g0.T) for r, g in zip(self.est_rot, self.gt_rot, strict=True)
        ]
        return 1000 * np.linalg.norm(dp, axis=1), np.array(ang)

    def rmsd(self) -> float:
        """mm on a linear trajectory, degrees on a rotation one (as the paper's table)."""
        pos, ang = self.errors()
        err = pos if self.case.axis in AXES[:3] else ang
        return float(np.sqrt(np.mean(err**2)))

    def worst_drivable(self, min_quality: float = DRIVE_QUALITY) -> tuple[float, float]:
        """The largest position (mm) and rotation (deg) error of a frame that could drive."""
        pos, ang = self.errors()
        ok = np.array(self.quality) >= min_quality
        return (
            float(pos[ok].max()) if ok.any() else 0.0,
            float(ang[ok].max()) if ok.any() else 0.0,
        )


Makers = dict[str, tuple[Callable[[], PoseEstimator], str, bool]]
"""name: (estimator factory, "palm" or "centroid" (the point it reports), uses depth)."""


def run_case(makers: Makers, case: Case, e: ManyHands) -> dict[str, Run]:
    """Every method on the same frames of one trajectory (a fresh track each)."""
    ests = {name: make() for name, (make, _, _) in makers.items()}
    runs = {name: Run(case, int(e.hold_s * e.fps)) for name in makers}
    for fr in frames(case, e):
        for name, est in ests.items():
            _, point, with_depth = makers[name]
            res = est.estimate(
                fr.landmarks_px,
                fr.depth_m if with_depth else None,
                e.camera,
                world_m=fr.world_m,
                stamp_s=fr.t_s,
            )
            run = runs[name]
            if res is None:  # hold the last pose: a missing frame still counts as error
                run.missing += 1
                if not run.est_pos:
                    continue
                pos, rot, q = run.est_pos[-1], run.est_rot[-1], 0.0
            else:
                pos, rot, q = res.position_m, res.rotation, res.quality
            run.est_pos.append(pos)
            run.est_rot.append(rot)
            run.quality.append(q)
            run.gt_pos.append(fr.palm_centre if point == "palm" else fr.centroid)
            run.gt_rot.append(fr.rotation)
    return runs


def summary(runs: list[Run], min_quality: float = DRIVE_QUALITY) -> dict[str, float]:
    """Mean RMSD (linear mm, angular deg), the worst trajectory of each and the worst
    drivable frame, plus how many frames could drive."""
    lin = [r.rmsd() for r in runs if r.case.axis in AXES[:3]]
    ang = [r.rmsd() for r in runs if r.case.axis in AXES[3:]]
    worst = [r.worst_drivable(min_quality) for r in runs]
    q = np.concatenate([np.array(r.quality) for r in runs])
    return {
        "linear_mm": float(np.sqrt(np.mean(np.square(lin)))) if lin else 0.0,
        "angular_deg": float(np.sqrt(np.mean(np.square(ang)))) if ang else 0.0,
        "worst_linear_mm": max(lin, default=0.0),
        "worst_angular_deg": max(ang, default=0.0),
        "worst_frame_mm": max((w[0] for w in worst), default=0.0),
        "worst_frame_deg": max((w[1] for w in worst), default=0.0),
        "drivable": float(np.mean(q >= min_quality)),
        "missing": float(sum(r.missing for r in runs)),
    }
