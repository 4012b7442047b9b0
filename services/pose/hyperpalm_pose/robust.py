"""The default estimator: palm-only plane, landmark rays on it, a rigid fit to the track's palm."""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, replace
from itertools import combinations
from typing import Any

import numpy as np

from hyperpalm_pose import lapack
from hyperpalm_pose.consistency import (
    UNTRUSTED_QUALITY,
    MotionGate,
    world_axes,
    world_normal_deg,
    world_rotation_deg,
)
from hyperpalm_pose.estimator import PoseEstimator, PoseResult
from hyperpalm_pose.filters import PoseFilter
from hyperpalm_pose.geometry import (
    F64,
    PALM,
    PALM_INDEX,
    cross3,
    det3,
    frame_from_axes,
    normalize,
    palm_frame,
    pixel_rays,
    tls_plane,
    vector_norm,
)
from hyperpalm_pose.nodepth import estimate_without_depth
from hyperpalm_pose.palm import knuckle_gap, median, palm_samples, patch_depth
from hyperpalm_pose.registry import register
from hyperpalm_pose.shapefit import ShapeFit, ShapeTracker
from hyperpalm_pose.windows import sample_windows
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import (
    geodesic_deg,
    matrix_to_rotvec,
    planar_rotation,
    quat_to_matrix,
    rotvec_to_matrix,
)

# Positions of the wrist, index, middle, ring and pinky knuckles within PALM.
_W, _I, _M, _P = 0, 1, 2, 4
_EX, _EY = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])


@dataclass(frozen=True)
class RobustOptions:
    """Each switch is one step of the ablation in the README; all on is the default."""

    palm_cloud: bool = True
    """Plane from depth inside the palm outline (else windows around all 21 landmarks)."""
    tls: bool = True
    """Total least squares with Tukey reweighting (else z = ax + by + c)."""
    ray_plane: bool = True
    """Palm landmarks = their rays cut with the plane (else patch-median depth)."""
    procrustes: bool = True
    """In-plane angle from a rigid fit of all five palm points (else wrist → middle)."""
    reject_outliers: bool = True
    """Drop the worst palm landmark if it does not fit the track's palm."""
    one_euro: bool = True
    """One Euro filter on the rotation (the position is already steadier than the lag it adds)."""
    filter_position: bool = False
    min_cutoff_hz: float = 3.0
    beta_pos: float = 50.0
    beta_rot: float = 8.0
    band_m: float = 0.04
    shrink: float = 0.8
    palm_half_thickness_m: float = 0.0125
    outlier_m: float = 0.007
    finger_m: float = 0.012
    """Palm depth samples this close to a finger in the image are left out (0: keep all)."""
    reference_frames: int = 30
    fps: float = 30.0
    max_world_deg: float = 35.0
    """The plane's normal may differ this much from the world landmarks' palm normal."""
    world_weight: int = 5
    """The world landmarks' palm counts as this many frames when the track's palm is learned."""
    palm_length_m: float = 0.0
    """Enrolled hand size (wrist to middle knuckle) for the no-depth path; 0: MediaPipe's."""
    nodepth_cutoff_hz: float = 1.5
    nodepth_beta: float = 20.0
    max_world_turn_deg: float = 35.0
    """The whole rotation may differ this much from the world landmarks' palm frame."""
    max_gap_mm: float = 12.0
    min_visible: float = 0.25
    """At least this share of the palm outline free of fingers in the image."""
    shape_fallback: bool = True
    """Untrusted frames report the track's hand shape fitted to pixels and depth, turned by
    the offset learned between it and the trusted frames, through the filter (else the last
    trusted pose)."""
    shape_cutoff_hz: float = 1.0
    """The filter's still-hand cut-off for those frames (their fit is noisier)."""
    max_shape_deg: float = 35.0
    """A trusted frame's rotation may differ this much from the shape fit (with the learned
    offset): a plane fitted to curled fingers is 30-90° off. Not tighter: on the demo's
    photos MediaPipe's shape differs from the depth by up to ~30° (a 12° bound refused 27 of
    their Open frames; in simulation it was worth 12° → 10.6° on the worst drivable frame)."""
    bias_frames: int = 90
    bias_prior_frames: int = 60
    """The offset starts at none, counted as this many frames: a few trusted frames (on a
    hand that hides most of its palm) cannot turn all the others."""
    shape_weight: float = 0.5
    """A trusted frame's rotation is at least this much the shape fit's (with the offset):
    this much when the plane agrees with the fit, all the fit's when it disagrees by more
    than ``shape_agree_deg`` (Tukey weights on the disagreement, below)."""
    shape_agree_deg: float = 16.0
    """The Tukey width of the plane's disagreement with the shape fit: the plane's share of
    the rotation and of the learned offset is (1 - (d / width)²)², so a plane that disagrees
    by much more than the track's frames usually do (part of the palm hidden, a finger taken
    for palm) neither turns the pose nor the offset. The width is at least this, and twice
    the median disagreement of the track's last ``shape_agree_frames`` trusted frames, so a
    track whose two sources differ throughout (MediaPipe's shape off, as on the demo photos)
    still learns the offset between them. Weighting instead of refusing: the trust bound
    stays ``max_shape_deg`` (dev split, 36 rotation runs: 2.64 → 2.23°; widths 8-16° and
    2-4× the median (replayed offline) all within 2.22-2.38°)."""
    shape_agree_frames: int = 60
    shape_agree_median: float = 2.0
    relearn_frames: int = 4
    """Frames in a row whose palm landmarks disagree with the track's palm (fewer than four
    inliers) while the world landmarks, the knuckle gap and the palm outline agree, after
    which the track's palm is learned again from the next frame. The palm is learned over the
    track's first trusted frames only, so one learned on a fist (its plane is the curled
    fingers) refused the open hand for as long as the track lasted: on the demo session,
    tracks started 3.3-3.7 s in refused 115 and 487 more frames than any other start (runs up
    to 5.3 s); with this, at most 4 frames in a row (modes stops after 0.25 s of low
    quality)."""


class RobustEstimator(PoseEstimator):
    """Stateful: learns the operator's palm shape over the first frames of a track."""

    method = "robust"

    def __init__(self, options: RobustOptions | None = None) -> None:
        self.o = o = options or RobustOptions()
        self.filter = PoseFilter(self.o.min_cutoff_hz, self.o.beta_pos, self.o.beta_rot)
        self.nodepth_filter = PoseFilter(o.nodepth_cutoff_hz, o.nodepth_beta, o.beta_rot)
        self.gate = MotionGate()
        self.shape = ShapeTracker()
        self.reset()

    def reset(self) -> None:
        self._visible = 1.0
        self._trusted: tuple[F64, F64] | None = None
        self.reference: F64 | None = None
        self.ref_count = 0
        self.frames = 0
        self.filter.reset()
        self.nodepth_filter.reset()
        self.gate.reset()
        self.shape.reset()
        self._bias_sum = np.eye(3)
        self._bias_n = float(self.o.bias_prior_frames)
        self._bias_rot = np.eye(3)
        self._disagree: deque[float] = deque(maxlen=self.o.shape_agree_frames)
        self._palm_refuted = 0

    def _restart(self) -> None:
        """The track's continuity restarted: learn the palm again, forget the filter."""
        self._forget_palm()
        self.filter.reset()

    def _forget_palm(self) -> None:
        """Learn the track's palm again, from the next frame on."""
        self.reference = None
        self.ref_count = 0
        self._palm_refuted = 0

    def estimate(
        self,
        landmarks_px: F64,
        depth_m: np.ndarray | None,
        intrinsics: Intrinsics,
        world_m: F64 | None = None,
        stamp_s: float | None = None,
    ) -> PoseResult | None:
        o, k = self.o, intrinsics
        uv = np.asarray(landmarks_px, dtype=np.float64)[:, :2]
        t_s = self.frames / o.fps if stamp_s is None else stamp_s
        self.frames += 1
        plane = None
        if depth_m is not None and np.isfinite(uv).all():
            plane = self._plane(depth_m, uv, k)
        if depth_m is None:
            return self.without_depth(uv, k, world_m, t_s)
        if plane is None:
            return self._palm_unseen(uv, depth_m, k, world_m, t_s)
        c, n, rms, valid_frac, z_ref = plane
        palm_uv = uv[PALM_INDEX]
        rays = pixel_rays(k, palm_uv)
        surface_hits = rays * (np.dot(c, n) / (rays @ n))[:, None]
        across = cross3(surface_hits[_I] - surface_hits[_P], surface_hits[_M] - surface_hits[_W])
        if np.dot(n, across) < 0:
            n = -n
        # Landmarks are joint centres, half a palm behind the skin the camera sees.
        mid = c - o.palm_half_thickness_m * n
        on_plane = rays * (np.dot(mid, n) / (rays @ n))[:, None]
        if o.ray_plane:
            pts = on_plane
        else:
            z = patch_depth(depth_m, palm_uv, 2, z_ref, o.band_m)
            pts = k.deproject(palm_uv[:, 0], palm_uv[:, 1], z + o.palm_half_thickness_m)
            pts = np.where((z > 0)[:, None], pts, on_plane)
        local: F64 | None = None
        keep = np.ones(5, dtype=bool)
        if o.procrustes:
            rotation, position, keep, local = self._rigid_fit(pts, n, world_m)
        else:
            rotation = frame_from_axes(pts[_M] - pts[_W], n)
            position = pts.mean(axis=0)
        inliers = int(keep.sum())
        # The depth at each landmark, near the palm's: for the shape fit and the knuckle gap.
        z_lm = patch_depth(depth_m, uv, 2, z_ref, o.band_m)
        fit = self._shape_fit(uv, world_m, depth_m, k, z_ref, z_lm)
        # Agreement with the landmarks' own geometry: the world landmarks' palm normal, and the
        # depth at the palm landmarks themselves against the fitted skin plane.
        axes = world_axes(world_m)
        world_deg = world_normal_deg(n, axes)
        gap_mm = 1000 * knuckle_gap(z_lm[PALM_INDEX][keep], rays[keep], c, n)
        turn_deg = world_rotation_deg(rotation, axes)
        agrees = (
            world_deg <= o.max_world_deg
            and turn_deg <= o.max_world_turn_deg
            and gap_mm <= o.max_gap_mm
            and self._visible >= o.min_visible
        )
        # Two of five palm landmarks off the track's palm: the three left cannot vouch for it.
        plausible = agrees and inliers >= 4
        self._palm_refuted = self._palm_refuted + 1 if agrees and inliers < 4 else 0
        if self._palm_refuted >= o.relearn_frames:
            self._forget_palm()
        shape_deg = 0.0 if fit is None else geodesic_deg(rotation, fit.rotation @ self._bias())
        geometry_ok = plausible and shape_deg <= o.max_shape_deg
        continuous, restarted = (
            self.gate.check(t_s, position, rotation) if geometry_ok else (False, False)
        )
        if restarted:
            self._restart()
        trusted = geometry_ok and continuous
        if trusted:
            if local is not None:
                self._learn(local, keep)
            if fit is not None:
                agree = self._agreement(shape_deg)
                self._learn_bias(fit.rotation, rotation, agree)
                weight = 1.0 - (1.0 - o.shape_weight) * agree
                if weight > 0:
                    rotation = blend(rotation, fit.rotation @ self._bias(), weight)
            if o.one_euro:
                filtered, rotation = self.filter(position, rotation, t_s)
                position = filtered if o.filter_position else position
            self._trusted = (position, rotation)
        else:
            position, rotation = self._untrusted_pose(fit, t_s, position, rotation)
        quality = valid_frac * math.exp(-rms / 0.006) * (0.6 + 0.4 * inliers / 5)
        quality = min(max(quality, 0.35), 1.0)
        if not trusted:
            quality = min(quality, UNTRUSTED_QUALITY)
        details = {
            "plane_rms_mm": 1000 * rms,
            "palm_valid": valid_frac,
            "inliers": float(inliers),
            "world_deg": world_deg,
            "world_turn_deg": turn_deg,
            "knuckle_gap_mm": gap_mm,
            "palm_visible": self._visible,
            "continuous": float(continuous),
            "shape_deg": shape_deg,
        }
        note = ""
        if not geometry_ok:
            note = "palm hidden or off the landmarks' geometry"
        elif not continuous:
            note = "jump: not a motion a hand can make in one frame"
        return PoseResult(
            position, rotation, quality, True, self.method, details, self.gate.track, note
        )

    def _untrusted_pose(
        self, fit: ShapeFit | None, t_s: float, position: F64, rotation: F64
    ) -> tuple[F64, F64]:
        """The best guess for a frame the checks did not trust (it will not drive): the shape
        fit turned by the learned offset, through the filter when it is a motion a hand could
        have made since the filter's last pose, else the last trusted pose, else the raw one."""
        o = self.o
        if o.shape_fallback and fit is not None:
            rotation = fit.rotation @ self._bias()
            last = self.filter.rot.x
            if o.one_euro and (last is None or self._possible_turn(rotation, t_s)):
                rotation = self.filter(fit.position, rotation, t_s, o.shape_cutoff_hz)[1]
            return fit.position, rotation
        if self._trusted is not None:
            return self._trusted
        return position, rotation

    def _possible_turn(self, rotation: F64, t_s: float) -> bool:
        lim = self.gate.limits
        t_last = self.filter.rot.t
        assert t_last is not None and self.filter.rot.x is not None
        dt = min(max(t_s - t_last, 1.0 / 60.0), 0.5)
        q = self.filter.rot.x
        last = quat_to_matrix(q / vector_norm(q))
        return geodesic_deg(rotation, last) <= lim.max_turn_dps * dt + lim.slack_deg

    def _palm_unseen(
        self, uv: F64, depth: np.ndarray, k: Intrinsics, world_m: F64 | None, t_s: float
    ) -> PoseResult | None:
        """A depth frame with too little palm depth for a plane. With depth at the landmarks:
        the shape fit, else the no-depth estimate, both held below the drive threshold (the
        no-depth distance comes from hand size, not from the depth this track drives on).
        With no depth on the hand at all it is a no-depth frame."""
        z = patch_depth(depth, uv, 2, None, self.o.band_m)
        if not (z > 0).any():
            return self.without_depth(uv, k, world_m, t_s)
        fit = self._shape_fit(uv, world_m, depth, k, float(np.median(z[z > 0])))
        note = "palm hidden: too little depth on the palm"
        if fit is not None:
            position, rotation = self._untrusted_pose(fit, t_s, fit.position, fit.rotation)
            return PoseResult(
                position, rotation, UNTRUSTED_QUALITY, True, self.method,
                {"palm_valid": 0.0}, self.gate.track, note,
            )  # fmt: skip
        res = self.without_depth(uv, k, world_m, t_s)
        if res is None:
            return None
        return replace(res, quality=min(res.quality, UNTRUSTED_QUALITY), note=note)

    def _shape_fit(
        self,
        uv: F64,
        world_m: F64 | None,
        depth: np.ndarray,
        k: Intrinsics,
        z_ref: float,
        z_lm: F64 | None = None,
    ) -> ShapeFit | None:
        """``z_lm``: the landmarks' depth near ``z_ref``, when already sampled."""
        if world_m is None or not np.isfinite(world_m).all():
            return None
        return self.shape.fit(
            uv, np.asarray(world_m, dtype=np.float64), depth, k, z_ref, self.o.band_m, z_lm
        )

    def _bias(self) -> F64:
        """The rotation (in hand axes) from the shape fit to the trusted frames, so untrusted
        frames continue the trusted ones instead of jumping by the two methods' difference."""
        return self._bias_rot

    def _agreement(self, shape_deg: float) -> float:
        """How much a trusted plane counts beside the shape fit (1: fully, 0: not at all), from
        its disagreement with the fit and the track's recent disagreements."""
        o = self.o
        width = o.shape_agree_deg
        if self._disagree:
            width = max(width, o.shape_agree_median * _median_of(self._disagree))
        self._disagree.append(shape_deg)
        return max(1.0 - (shape_deg / width) ** 2, 0.0) ** 2

    def _learn_bias(self, shape_rotation: F64, rotation: F64, weight: float = 1.0) -> None:
        if weight <= 0:
            return
        self._bias_n = min(self._bias_n + weight, self.o.bias_frames)
        step = weight / self._bias_n
        self._bias_sum += step * (shape_rotation.T @ rotation - self._bias_sum)
        self._bias_rot = _nearest_rotation(self._bias_sum)

    def without_depth(
        self, uv: F64, k: Intrinsics, world_m: F64 | None, t_s: float
    ) -> PoseResult | None:
        """The no-depth path, through the same continuity gate as depth frames; its position
        is filtered too (depth from hand size jitters with every landmark)."""
        res = estimate_without_depth(uv, k, world_m, self.method, self.o.palm_length_m)
        if res is None:
            return None
        continuous, restarted = self.gate.check(t_s, res.position_m, res.rotation)
        if restarted:
            self.nodepth_filter.reset()
        position, rotation = res.position_m, res.rotation
        note = res.note
        if continuous:
            position, rotation = self.nodepth_filter(position, rotation, t_s)
        else:
            note = "jump: not a motion a hand can make in one frame"
        details = {**res.details, "continuous": float(continuous)}
        quality = res.quality if continuous else min(res.quality, UNTRUSTED_QUALITY)
        return replace(
            res,
            position_m=position,
            rotation=rotation,
            quality=quality,
            details=details,
            track=self.gate.track,
            note=note,
        )

    def _plane(
        self, depth: np.ndarray, uv: F64, k: Intrinsics
    ) -> tuple[F64, F64, float, float, float] | None:
        o = self.o
        if o.palm_cloud:
            pts, valid_frac, self._visible = palm_samples(depth, uv, k, o.shrink, o.finger_m)
        else:
            uu, vv, zz = sample_windows(depth, uv, 7)
            ok = zz > 0
            pts = k.deproject(uu[ok].astype(np.float64), vv[ok].astype(np.float64), zz[ok])
            valid_frac, self._visible = float(ok.mean()), 1.0
        if len(pts) < 12:
            return None
        z_ref = median(pts[:, 2])
        # Background rejection: the palm is a thin slab near its median depth.
        pts = pts.T[:, np.abs(pts[:, 2] - z_ref) < o.band_m].T  # keeps deproject's layout
        if len(pts) < 12:
            return None
        if not o.tls:
            a = np.column_stack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
            coef = np.linalg.lstsq(a, pts[:, 2], rcond=None)[0]
            n = normalize(np.array([coef[0], coef[1], -1.0]))
            c = pts.mean(axis=0)
            return c, n, float(np.std((pts - c) @ n)), valid_frac, z_ref
        c, n, rms, r = tls_plane(pts, np.ones(len(pts)))
        for _ in range(2):
            scale = max(4.685 * 1.4826 * median(np.abs(r)), 0.003)
            w = np.maximum(1 - (r / scale) ** 2, 0.0) ** 2  # Tukey biweight
            if w.sum() < 6:
                break
            c, n, rms, r = tls_plane(pts, w)
        return c, n, rms, valid_frac, z_ref

    def _rigid_fit(self, pts: F64, n: F64, world_m: F64 | None) -> tuple[F64, F64, np.ndarray, F64]:
        """Rotation (z = n), palm centre, inlier mask and the points in hand coordinates, by
        2-D Procrustes in the plane against the track's palm."""
        o = self.o
        if self.reference is None:
            base = frame_from_axes(pts[_M] - pts[_W], n)
            seen = ((pts - pts.mean(axis=0)) @ base)[:, :2]
            self.reference = seen
            if world_m is not None and np.isfinite(world_m).all():
                # The world landmarks' palm has no 2-D outliers: a steadier start than one
                # frame's pixels, at the size this frame shows.
                centre, axes = palm_frame(np.asarray(world_m, dtype=np.float64))
                own = ((np.asarray(world_m)[list(PALM)] - centre) @ axes)[:, :2]
                size = np.sum(np.linalg.norm(seen, axis=1)) / np.sum(np.linalg.norm(own, axis=1))
                self.reference = own * size
                self.ref_count = o.world_weight
        e1 = normalize(cross3(_EY, n))
        if float(e1 @ e1) < 0.25:
            e1 = normalize(cross3(_EX, n))
        e2 = cross3(n, e1)
        plane_axes = np.empty((3, 2))
        plane_axes[:, 0], plane_axes[:, 1] = e1, e2
        q = pts @ plane_axes
        keep = np.ones(5, dtype=bool)
        if o.reject_outliers:
            keep = consensus(self.reference, q, o.outlier_m)
        ang, t = procrustes_2d(self.reference, q, keep)
        x = math.cos(ang) * e1 + math.sin(ang) * e2
        y = cross3(n, x)
        rotation = np.empty((3, 3))
        rotation[:, 0], rotation[:, 1], rotation[:, 2] = x, y, n
        surface = t[0] * e1 + t[1] * e2 + np.dot(pts.sum(axis=0) / len(pts), n) * n
        local = (pts - surface) @ rotation[:, :2]
        return rotation, surface, keep, local

    def _learn(self, local: F64, keep: np.ndarray) -> None:
        """Learn this hand's palm over the track's first trusted frames: a running mean of the
        inliers in hand coordinates."""
        if (
            self.reference is None
            or self.ref_count >= self.o.reference_frames + self.o.world_weight
        ):
            return
        self.ref_count += 1
        upd = self.reference + (local - self.reference) / self.ref_count
        self.reference = np.where(keep[:, None], upd, self.reference)
        self.reference = self.reference - self.reference.mean(axis=0)


def _nearest_rotation(m: F64) -> F64:
    u, _, vt = lapack.svd(m)
    if det3(u @ vt) < 0:
        u = u * np.array([1.0, 1.0, -1.0])
    return np.asarray(u @ vt)


def _median_of(values: deque[float]) -> float:
    """``np.median`` of a few floats, without building an array."""
    v = sorted(values)
    h = len(v) // 2
    return v[h] if len(v) % 2 else (v[h - 1] + v[h]) / 2


def blend(a: F64, b: F64, w: float) -> F64:
    """The rotation ``w`` of the way from ``a`` to ``b``."""
    return np.asarray(rotvec_to_matrix(w * matrix_to_rotvec(b @ a.T)) @ a)


def procrustes_2d(ref: F64, q: F64, keep: np.ndarray) -> tuple[float, F64]:
    """Angle and translation with R(angle) ref + t ≈ q over the kept points.

    On Python floats (a handful of points), summed in numpy's order for so few (one after the
    other, from the first): the same bits as the array arithmetic, at a fraction of its calls."""
    pairs = [(a, b) for a, b, k in zip(ref.tolist(), q.tolist(), keep.tolist(), strict=True) if k]
    (ax, ay), (bx, by) = pairs[0]
    for (x, y), (u, v) in pairs[1:]:
        ax, ay, bx, by = ax + x, ay + y, bx + u, by + v
    m = len(pairs)
    ax, ay, bx, by = ax / m, ay / m, bx / m, by / m
    s = c = -0.0
    for (x, y), (u, v) in pairs:
        x, y, u, v = x - ax, y - ay, u - bx, v - by
        s += x * v - y * u
        c += x * u + y * v
    ang = math.atan2(s, c)
    co, si = math.cos(ang), math.sin(ang)
    return ang, np.array([bx - (co * ax - si * ay), by - (si * ax + co * ay)])


def apply_2d(ref: F64, ang: float, t: F64) -> F64:
    return ref @ planar_rotation(ang).T + t


SUBSETS = np.array([[i not in drop for i in range(5)] for drop in combinations(range(5), 2)])
"""Every three of the five palm landmarks (10 × 5 masks): a jump of up to two cannot steer all."""
_SUBSETS_F = SUBSETS.astype(np.float64)


def consensus(ref: F64, q: F64, tol_m: float) -> np.ndarray:
    """The palm landmarks that agree with the fit most of them support (at least three).

    Each three-landmark fit (all ten at once) votes with the landmarks within ``tol_m`` of it;
    the largest set, then the smallest residual, wins. A greedy worst-first rejection let one
    large jump pull the fit onto it and drop a good landmark instead."""
    m = _SUBSETS_F
    # Points as complex numbers: a fit's rotation is the phase of sum(conj(a) b).
    zr, zq = _as_complex(ref), _as_complex(q)
    ca, cb = (m @ zr) / 3.0, (m @ zq) / 3.0
    a0 = zr[None] - ca[:, None]
    b0 = zq[None] - cb[:, None]
    turn = np.exp(1j * np.angle((m * (a0.conj() * b0)).sum(axis=1)))
    res = np.abs(turn[:, None] * a0 + cb[:, None] - zq[None])
    agree = res <= tol_m
    # The most landmarks in agreement, then the smallest residual, then the first (lexsort's
    # order), on Python numbers.
    count, spread = agree.sum(axis=1).tolist(), (res * agree).sum(axis=1).tolist()
    best = min(range(len(count)), key=lambda i: (-count[i], spread[i]))
    keep = agree[best]
    return keep if keep.sum() >= 3 else np.ones(5, dtype=bool)


def _as_complex(p: F64) -> np.ndarray:
    """(N, 2) points as N complex numbers x + iy (a view, no arithmetic)."""
    return np.ascontiguousarray(p, dtype=np.float64).view(np.complex128)[:, 0]


@register("robust")
def _robust(**options: Any) -> RobustEstimator:
    return RobustEstimator(RobustOptions(**options))
