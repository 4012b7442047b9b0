"""Both methods on the real SR305 depth frames: per-axis jitter under MediaPipe-like landmark noise.

    .venv/bin/python services/pose/bench/real_depth.py

The frames have no colour and no landmarks, so plausible landmarks are derived from the hand
blob: the nearest depth blob is the hand; its distance-transform maximum is the palm centre
and the maximum distance the palm radius. Candidate finger directions: the centroid of what an
opening wider than a finger removes, away from the forearm below the palm, and straight up.
The template hand is scaled to the palm radius, pointed each way and projected; the direction
that puts most landmarks on the blob wins (bench/plots/sr305_landmarks.png shows the result).
Each frame is then treated as a one-second static hold (30 frames at 30 fps) with fresh
landmark noise per frame, and the spread of each method's pose is the jitter.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from hyperpalm_hand_model import hand_shape
from hyperpalm_pose import create_estimator
from hyperpalm_pose.geometry import F64
from hyperpalm_pose.sim.render import LandmarkNoise, SensorModel
from hyperpalm_pose.sim.ur3 import chordal_mean
from hyperpalm_schemas.camera_model import Intrinsics
from hyperpalm_schemas.rotations import matrix_to_rotvec

SR305 = Intrinsics(fx=476.007, fy=476.007, cx=313.683, cy=242.755, width=640, height=480)
DEPTH_UNIT_M = 0.000125
PALM_RADIUS_M = 0.036
"""Radius of the largest disc inside an adult palm (the template's palm, to scale)."""
HOLD = 30


def data_dir() -> Path:
    default = Path(__file__).resolve().parents[3] / ".." / "shared" / "data"
    return Path(os.environ.get("HYPERPALM_DATA", default)) / "depth" / "sr305"


def derive_landmarks(depth: np.ndarray) -> F64 | None:
    """21 plausible landmark pixels from the nearest blob, or None if there is no hand."""
    valid = depth > 0
    if valid.sum() < 500:
        return None
    near = np.percentile(depth[valid], 1)
    mask = (valid & (depth < near + 0.07)).astype(np.uint8)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask)
    if n < 2:
        return None
    hand = (labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
    dist = cv2.distanceTransform(hand, cv2.DIST_L2, 5)
    cv_, cu = np.unravel_index(int(np.argmax(dist)), dist.shape)
    r_px = float(dist[cv_, cu])
    # Opening with a disc wider than a finger keeps palm and forearm; what it removes near the
    # palm is the fingers, so they give the hand's direction.
    size = max(3, int(1.2 * r_px) | 1)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (size, size))
    residue = (hand & ~cv2.morphologyEx(hand, cv2.MORPH_OPEN, disc).astype(bool)).astype(np.uint8)
    # A small opening drops the slivers along the forearm's ragged edges; fingers survive it.
    small = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (7, 7))
    residue = cv2.morphologyEx(residue, cv2.MORPH_OPEN, small)
    vv, uu = np.nonzero(residue)
    near = np.hypot(uu - cu, vv - cv_) < 4 * r_px
    candidates = [np.array([0.0, -1.0])]
    if near.sum() >= 30:
        candidates.append(np.array([uu[near].mean() - cu, vv[near].mean() - cv_]))
    hv, hu = np.nonzero(hand)
    below = hv > cv_ + 1.6 * r_px
    if below.sum() > 50:
        candidates.append(-np.array([hu[below].mean() - cu, hv[below].mean() - cv_]))
    lm = hand_shape(flex_deg=np.full(4, 10.0)).landmarks
    s = r_px / PALM_RADIUS_M
    best, best_score = None, -1.0
    for f in candidates:
        # The landmarks must land on the blob: keep the direction that puts most of them there.
        f = f / max(float(np.linalg.norm(f)), 1e-9)
        uv = np.array([cu, cv_]) + s * (lm[:, 0:1] * np.array([-f[1], f[0]]) + lm[:, 1:2] * f)
        ui = np.clip(np.rint(uv[:, 0]).astype(int), 0, hand.shape[1] - 1)
        vi = np.clip(np.rint(uv[:, 1]).astype(int), 0, hand.shape[0] - 1)
        score = float(hand[vi, ui].mean())
        if score > best_score:
            best, best_score = uv, score
    return best


def jitter(method: str, uv: F64, depth: np.ndarray, seed: int) -> F64 | None:
    """Per-axis standard deviation (x, y, z mm; about x, y, z deg) over a static hold."""
    est = create_estimator(method)
    noise = LandmarkNoise(SensorModel(), np.random.default_rng(seed))
    pos, rot = [], []
    for i in range(HOLD):
        res = est.estimate(noise.apply(uv), depth, SR305, stamp_s=i / 30)
        if res is None:
            return None
        pos.append(res.position_m)
        rot.append(res.rotation)
    mean_r = chordal_mean(rot)
    ang = np.array([np.degrees(matrix_to_rotvec(r @ mean_r.T)) for r in rot])
    return np.concatenate([1000 * np.std(pos, axis=0), np.sqrt(np.mean(ang**2, axis=0))])


def main() -> None:
    root = data_dir()
    files = sorted(root.glob("*/*.png"))
    if not files:
        print(f"no SR305 frames under {root}; set HYPERPALM_DATA")
        return
    rows: dict[str, list[F64]] = {"paper": [], "robust": []}
    for n, f in enumerate(files):
        raw = cv2.imread(str(f), cv2.IMREAD_UNCHANGED)
        if raw is None:
            continue
        depth = raw.astype(np.float32) * DEPTH_UNIT_M
        uv = derive_landmarks(depth)
        if uv is None:
            print(f"{f.parent.name}/{f.name}: no hand blob")
            continue
        for method in rows:
            j = jitter(method, uv, depth, n)
            if j is not None:
                rows[method].append(j)
    print(
        f"{len(files)} SR305 frames, {HOLD}-frame static holds, landmark noise as in the benchmark"
    )
    print("| method | x mm | y mm | z mm | about x ° | about y ° | about z ° | frames |")
    print("|---|---|---|---|---|---|---|---|")
    for method, js in rows.items():
        m = np.sqrt(np.mean(np.array(js) ** 2, axis=0))
        print(f"| {method} | " + " | ".join(f"{v:.2f}" for v in m) + f" | {len(js)} |")


if __name__ == "__main__":
    main()
