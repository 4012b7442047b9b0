"""Turns a bench recording into per-stage latencies, CPU, drops, backlog and the goal verdicts.

Frames are matched across stages by the camera capture stamp every header carries
(``origin_stamp_ns``); a stage's latency is the difference between its output's stamp and its
input's stamp for the same frame. Pure functions: no bus, no clock.
"""

from __future__ import annotations

import csv
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from hyperpalm_runtime.stats import dist
from hyperpalm_schemas import keys
from hyperpalm_tools.bench_collect import HealthSample, PoseSeen, Recording, Seen

GOAL_E2E_P99_MS = 60.0
GOAL_E2E_FLOORS = 3.0
"""End-to-end p99 may exceed MediaPipe's p99 by this many transport floors (p99)."""
GOAL_OVERHEAD_FLOORS = 2.0
"""All but MediaPipe at p99, in transport floors (p99)."""
GOAL_LOST_PCT = 1.0
GOAL_GAIT_JITTER_P99_MS = 1.0
CPU_BUDGET_PCT: dict[str, float] = {
    "camera": 25.0,
    "gesture": 65.0,
    "pose": 25.0,
    "modes": 15.0,
    "gait": 20.0,
    "servo_bridge": 25.0,
    "console": 15.0,
}
"""Each service's CPU budget, % of one core at 30 fps on the demo source (the README's table):
a run over it names the service. The camera's includes the demo renderer, the bridge's the
MuJoCo sim; on the robot, the gait and the bridge's Python fit in 10 % of an x86 core."""
JITTER_WINDOW_S = 20.0
"""LoopStats keeps 2000 ticks: at 100 Hz a Health sample covers the last 20 s."""

STAGES: tuple[tuple[str, str], ...] = (
    ("camera → bus", "capture stamp → colour frame received by the bench (encode + transport)"),
    ("camera → gesture", "capture → landmarks published, minus the landmarker's own time"),
    (
        "  queued behind MediaPipe",
        "camera → gesture minus camera → bus (bench receipt ≈ gesture's)",
    ),
    ("landmarks (MediaPipe)", "HandLandmarks.processing_ms: colour convert + landmarker call"),
    ("classification", "landmarks published → gesture published (MLP + filter)"),
    ("  MLP + filter", "Gesture.processing_ms − HandLandmarks.processing_ms (own time)"),
    ("pose", "landmarks published → hand pose published"),
    ("  estimator", "HandPose.processing_ms (own time)"),
    ("modes", "later of gesture/pose → first body command carrying the frame"),
    ("gait tick", "body command → first joint targets carrying the frame"),
    ("servo write", "joint targets → first joint states after the write (same tick)"),
    ("end to end → joint targets", "capture stamp → first joint targets carrying the frame"),
    ("end to end → servo write", "capture stamp → first joint states carrying the frame"),
    ("all but MediaPipe", "end to end → joint targets, minus the landmarker's time"),
)


def first_by_origin(items: list[Seen]) -> dict[int, Seen]:
    """The earliest message per origin stamp (0 = derived from no frame, skipped)."""
    out: dict[int, Seen] = {}
    for s in items:
        if s.origin_ns > 0 and (s.origin_ns not in out or s.stamp_ns < out[s.origin_ns].stamp_ns):
            out[s.origin_ns] = s
    return out


def _ms(ns: int) -> float:
    return ns / 1e6


def frame_latencies(rec: Recording) -> dict[str, list[tuple[int, float]]]:
    """Per stage, (origin stamp, latency ms) for every frame that reached it."""
    by = {name: first_by_origin(rec.seen.get(name, [])) for name in _TOPICS}
    color, lm, ge, po, cmd, tgt, st = (by[name] for name in _TOPICS)
    out: dict[str, list[tuple[int, float]]] = {name: [] for name, _ in STAGES}

    def add(stage: str, origin: int, value: float) -> None:
        out[stage].append((origin, value))

    for o, c in color.items():
        add("camera → bus", o, _ms(c.recv_ns - o))
    for o, lmk in lm.items():
        add("camera → gesture", o, _ms(lmk.stamp_ns - o) - lmk.processing_ms)
        add("landmarks (MediaPipe)", o, lmk.processing_ms)
        if o in color:
            add(
                "  queued behind MediaPipe",
                o,
                _ms(lmk.stamp_ns - color[o].recv_ns) - lmk.processing_ms,
            )
        if o in ge:
            add("classification", o, _ms(ge[o].stamp_ns - lmk.stamp_ns))
            add("  MLP + filter", o, ge[o].processing_ms - lmk.processing_ms)
        if o in po:
            add("pose", o, _ms(po[o].stamp_ns - lmk.stamp_ns))
            add("  estimator", o, po[o].processing_ms)
    for o, c in cmd.items():
        inputs = [m.stamp_ns for m in (ge.get(o), po.get(o)) if m is not None]
        if inputs:
            add("modes", o, _ms(c.stamp_ns - max(inputs)))
        if o in tgt:
            add("gait tick", o, _ms(tgt[o].stamp_ns - c.stamp_ns))
    for o, t in tgt.items():
        add("end to end → joint targets", o, _ms(t.stamp_ns - o))
        if o in lm:
            add("all but MediaPipe", o, _ms(t.stamp_ns - o) - lm[o].processing_ms)
        if o in st:
            add("servo write", o, _ms(st[o].stamp_ns - t.stamp_ns))
            add("end to end → servo write", o, _ms(st[o].stamp_ns - o))
    return out


_TOPICS = tuple(
    t.name
    for t in (
        keys.COLOR,
        keys.LANDMARKS,
        keys.GESTURE,
        keys.HAND_POSE,
        keys.BODY_COMMAND,
        keys.JOINT_TARGETS,
        keys.JOINT_STATES,
    )
)


MIN_FIT_POINTS = 10


PARTS: tuple[str, ...] = ("camera → gesture", "later of gesture/pose", "modes", "gait tick")
"""The parts that add up to "all but MediaPipe" for one frame: capture to landmarks (minus the
landmarker), landmarks to the later of gesture and pose, that to the body command, that to the
joint targets."""
SLOWEST_SHARE = 0.01
MIN_SLOWEST = 5


def slowest_frames(lat: dict[str, list[tuple[int, float]]]) -> dict[str, Any]:
    """Where "all but MediaPipe" went in its slowest 1 % of frames (at least 5), against its
    median frame: the mean of each part, how often pose was the later input, and the pose
    estimator's own time. Empty for a run with too few frames."""
    by = {name: dict(lat[name]) for name in ("classification", "pose", "  estimator")}
    parts = {name: dict(lat[name]) for name in ("camera → gesture", "modes", "gait tick")}
    rows: list[tuple[float, dict[str, float], bool, float]] = []
    for o, total in lat["all but MediaPipe"]:
        inputs = [by[n][o] for n in ("classification", "pose") if o in by[n]]
        if not inputs or any(o not in parts[n] for n in parts):
            continue
        each = {
            "camera → gesture": parts["camera → gesture"][o],
            "later of gesture/pose": max(inputs),
            "modes": parts["modes"][o],
            "gait tick": parts["gait tick"][o],
        }
        pose_later = o in by["pose"] and by["pose"][o] >= max(inputs)
        rows.append((total, each, pose_later, by["  estimator"].get(o, float("nan"))))
    if len(rows) < 2 * MIN_SLOWEST:
        return {}
    rows.sort(key=lambda r: r[0])
    k = max(MIN_SLOWEST, round(SLOWEST_SHARE * len(rows)))

    def summary(chosen: list[tuple[float, dict[str, float], bool, float]]) -> dict[str, Any]:
        return {
            "n": len(chosen),
            "total_ms": float(np.mean([r[0] for r in chosen])),
            "parts_ms": {p: float(np.mean([r[1][p] for r in chosen])) for p in PARTS},
            "pose_later_pct": 100.0 * sum(r[2] for r in chosen) / len(chosen),
            "estimator_ms": float(np.nanmean([r[3] for r in chosen])),
        }

    mid = len(rows) // 2
    half = max(1, k // 2)
    return {
        "slowest": {**summary(rows[-k:]), "from_ms": rows[-k][0]},
        "median": summary(rows[max(0, mid - half) : mid + half]),
    }


def write_frames_csv(lat: dict[str, list[tuple[int, float]]], path: Path) -> None:
    """One row per capture (by capture stamp): its stamp and each stage's latency in ms,
    empty where the frame never reached the stage."""
    by = {name: dict(lat[name]) for name, _ in STAGES}
    origins = sorted({o for values in by.values() for o in values})
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["capture_stamp_ns", *(name.strip() for name, _ in STAGES)])
        for o in origins:
            out.writerow([o, *(f"{by[n][o]:.3f}" if o in by[n] else "" for n, _ in STAGES)])


def slope_ms_per_min(points: list[tuple[int, float]]) -> float:
    """Least-squares slope of latency against capture time, in ms per minute."""
    if len(points) < MIN_FIT_POINTS:
        return float("nan")
    t = np.array([p[0] for p in points], dtype=np.float64) / 60e9
    y = np.array([p[1] for p in points], dtype=np.float64)
    t -= t.mean()
    denom = float((t * t).sum())
    return float((t * (y - y.mean())).sum() / denom) if denom > 0 else float("nan")


def backlog(
    points: list[tuple[int, float]], span_s: float, frame_interval_ms: float = 1000.0 / 30.0
) -> dict[str, Any]:
    """Does latency grow over the run? The fitted rise over the whole run, and halves' medians.

    A queue that gains a frame makes every later frame wait one more frame interval, so the
    latency is called growing when the fitted rise exceeds a frame interval (and a fifth of
    the median). Smaller rises come from the demo script's 21 s loop, which a run rarely spans
    a whole number of times: they move both ways from run to run."""
    slope = slope_ms_per_min(points)
    ys = [p[1] for p in sorted(points)]
    half = len(ys) // 2
    first = float(np.median(ys[:half])) if half else float("nan")
    second = float(np.median(ys[half:])) if half else float("nan")
    rise = slope * span_s / 60.0 if math.isfinite(slope) else float("nan")
    p50 = float(np.median(ys)) if ys else float("nan")
    growing = bool(math.isfinite(rise) and rise > max(frame_interval_ms, 0.2 * p50))
    return {
        "slope_ms_per_min": slope,
        "rise_over_run_ms": rise,
        "first_half_p50_ms": first,
        "second_half_p50_ms": second,
        "growing": growing,
    }


def cpu_percent(samples: list[HealthSample]) -> float:
    """CPU time between the first and last Health, over the wall time between them, in %."""
    if len(samples) < 2:
        return float("nan")
    a, b = samples[0], samples[-1]
    wall = (b.recv_ns - a.recv_ns) / 1e9
    return 100.0 * (b.cpu_s - a.cpu_s) / wall if wall > 0 else float("nan")


def cpu_budget(cpu: dict[str, float], fps: float) -> dict[str, Any]:
    """Each budgeted service's CPU against its budget (scaled to ``fps`` from 30 for all but the
    100 Hz loops), and the services over it."""
    rows: dict[str, dict[str, float]] = {}
    for name, budget in CPU_BUDGET_PCT.items():
        if name not in cpu or math.isnan(cpu[name]):
            continue
        scaled = budget if name in ("gait", "servo_bridge") else budget * fps / 30.0
        rows[name] = {"pct": cpu[name], "budget_pct": scaled}
    return {"services": rows, "over": [n for n, r in rows.items() if r["pct"] > r["budget_pct"]]}


def _count_delta(samples: list[HealthSample], pattern: str) -> int | None:
    found = [re.search(pattern, s.detail) for s in samples]
    nums = [int(m.group(1)) for m in found if m]
    return nums[-1] - nums[0] if len(nums) >= 2 else None


def loop_jitter(samples: list[HealthSample], start_ns: int) -> dict[str, float]:
    """Worst p99/p50 tick lateness among Health samples whose window lies inside the run."""
    inside = [s for s in samples if s.recv_ns - start_ns >= JITTER_WINDOW_S * 1e9]
    use = inside or samples[-1:]
    if not use:
        nan = float("nan")
        return {"late_p50_ms": nan, "late_p99_ms": nan, "tick_hz": nan, "tick_p99_ms": nan}
    return {
        "late_p50_ms": max(s.late_p50_ms for s in use),
        "late_p99_ms": max(s.late_p99_ms for s in use),
        "tick_hz": float(np.median([s.tick_hz for s in use])),
        "tick_p99_ms": max(s.tick_p99_ms for s in use),
    }


def frames(rec: Recording) -> dict[str, Any]:
    """Camera frames heard, how many produced landmarks, and overwrites reported in Health."""
    color = rec.seen.get(keys.COLOR.name, [])
    landmark_seqs = {s.frame_seq for s in rec.seen.get(keys.LANDMARKS.name, [])}
    last = max((s.origin_ns for s in rec.seen.get(keys.LANDMARKS.name, [])), default=0)
    # Frames captured after the last landmarks may still be in flight when the run stops.
    judged = [s for s in color if s.origin_ns <= last]
    dropped = sum(1 for s in judged if s.seq not in landmark_seqs)
    camera = rec.health.get("camera", [])
    # Captures the camera did not send while the landmarker was busy: lost to the pipeline too.
    at_source = _count_delta(camera, r"(\d+) skipped at source") or 0
    captured = len(judged) + at_source
    return {
        "camera": len(judged),
        "landmarks": len(judged) - dropped,
        "dropped": dropped,
        "dropped_pct": 100.0 * dropped / len(judged) if judged else float("nan"),
        "skipped_at_source": at_source,
        "lost_pct": 100.0 * (dropped + at_source) / captured if captured else float("nan"),
        "gesture_latest_overwrites": _count_delta(rec.health.get("gesture", []), r"(\d+) skipped"),
        "camera_grab_overwrites": _count_delta(camera, r"(\d+) dropped"),
    }


def engagements(rec: Recording) -> dict[str, Any]:
    """How the run's engagements ended: how many Opens engaged, and each stop's reason with its
    count (the reason up to its first " (", so stops that differ only in a measured value are
    counted together; one full reason of each is kept), with how long each engagement drove."""
    engaged = 0
    stops: dict[str, dict[str, Any]] = {}
    since_ns = 0
    for change in rec.mode_changes:
        if change.phase == "active":
            engaged, since_ns = engaged + 1, change.recv_ns
        elif since_ns:
            kind = change.reason.split(" (", 1)[0]
            entry = stops.setdefault(kind, {"count": 0, "example": change.reason, "drove_s": []})
            entry["count"] += 1
            entry["drove_s"].append((change.recv_ns - since_ns) / 1e9)
            since_ns = 0
    return {"engaged": engaged, "stops": stops}


def pose_notes(poses: list[PoseSeen]) -> dict[str, Any]:
    """What the hand poses said of themselves: how many were valid and with depth, how many
    carried a note (the pose service's reason for a quality it will not drive on), by note,
    and the longest run of consecutive valid poses with a note (frames, and ms from the first
    one's capture to the last's): the modes service stops an engagement once low quality lasts
    its ``low_quality_timeout_s``."""
    valid = [p for p in sorted(poses, key=lambda p: p.origin_ns) if p.valid]
    by_note: dict[str, int] = {}
    start = 0  # where the current run of noted poses began
    best = (0, 0)  # the longest run so far: (start, length)
    for i, p in enumerate(valid):
        if not p.note:
            start = i + 1
            continue
        by_note[p.note] = by_note.get(p.note, 0) + 1
        if i + 1 - start > best[1]:
            best = (start, i + 1 - start)
    first, length = best
    return {
        "valid": len(valid),
        "with_depth": sum(p.has_depth for p in valid),
        "noted": sum(by_note.values()),
        "by_note": dict(sorted(by_note.items(), key=lambda kv: -kv[1])),
        "longest_run": length,
        "longest_run_ms": (
            (valid[first + length - 1].origin_ns - valid[first].origin_ns) / 1e6 if length else 0.0
        ),
    }


HOPS: tuple[tuple[str, str, str], ...] = (
    ("camera → gesture", keys.COLOR.name, keys.LANDMARKS.name),
    ("landmarks → gesture", keys.LANDMARKS.name, keys.GESTURE.name),
    ("landmarks → pose", keys.LANDMARKS.name, keys.HAND_POSE.name),
    ("pose → modes", keys.HAND_POSE.name, keys.BODY_COMMAND.name),
    ("modes → gait", keys.BODY_COMMAND.name, keys.JOINT_TARGETS.name),
    ("gait → servo bridge", keys.JOINT_TARGETS.name, keys.JOINT_STATES.name),
)
"""Each hop: its name, the key its service reads, the key it writes."""


def queue_depth(inputs: list[Seen], outputs: list[Seen]) -> list[tuple[int, int]]:
    """Per output frame (origin stamp, depth): how many newer frames the hop's input key had
    already carried when the service published this one. A latest-only hop that keeps up
    shows 0 (sometimes 1); a FIFO that grows anywhere before the service (a socket buffer, a
    queue in a callback) shows a depth that climbs over the run."""
    first_in = first_by_origin(inputs)
    if not first_in:
        return []
    origin = np.array(sorted(first_in), dtype=np.int64)
    stamp = np.array([first_in[o].stamp_ns for o in origin], dtype=np.int64)
    out = []
    for o, s in sorted(first_by_origin(outputs).items()):
        out.append((o, int(((origin > o) & (stamp <= s.stamp_ns)).sum())))
    return out


def queue_depths(rec: Recording) -> dict[str, dict[str, Any]]:
    """Every hop's queue depth: p50, p99, max and the first and second halves' means (a
    growing queue has a larger second half)."""
    report: dict[str, dict[str, Any]] = {}
    for name, key_in, key_out in HOPS:
        depth = [d for _, d in queue_depth(rec.seen.get(key_in, []), rec.seen.get(key_out, []))]
        half = len(depth) // 2
        nan = float("nan")
        d = dist(depth)
        report[name] = {
            "n": d["n"],
            "p50": d["p50"],
            "p99": d["p99"],
            "max": d["max"],
            "first_half_mean": float(np.mean(depth[:half])) if half else nan,
            "second_half_mean": float(np.mean(depth[half:])) if half else nan,
        }
    return report
