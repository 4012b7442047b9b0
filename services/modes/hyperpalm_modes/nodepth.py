"""The no-depth driving mode, and which poses may drive against the latched one (pure).

A webcam gives poses from landmarks alone (``HandPose.has_depth`` false): the distance comes
from the hand's size, so motion along the camera's axis is the least certain. Such a latch
drives with its own gains and limits: the robot axis that follows the camera axis gets a
smaller gain and limit and a wider dead zone, and rotations a smaller gain and a wider dead
zone. A pose only ever drives against a latch of the same kind and the same track: across a
restart of the pose's continuity, or between depth and no-depth poses, the difference is not
the hand's motion.
"""

from __future__ import annotations

from hyperpalm_modes.pairing import Frame, problem
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_modes.state_machine import Trigger
from hyperpalm_schemas import HandPose

# Robot axis (x forward, y left, z up) -> the mapping fields that axis drives.
_AXIS_FIELDS = {0: ("vx_gain", "vx_dead_m", "vx_max"), 1: ("vy_gain", "vy_dead_m", "vy_max")}
_AXIS_FIELDS[2] = ("z_gain", "z_dead_m", "z_max")


def nodepth_settings(s: ModesSettings) -> ModesSettings:
    """``s`` with the no-depth gains, dead zones and limits."""
    axes = (s.robot_x_axis, s.robot_y_axis, s.robot_z_axis)
    camera_axis = next(i for i, a in enumerate(axes) if a[1] == "z")
    gain, dead, limit = _AXIS_FIELDS[camera_axis]
    update: dict[str, float] = {
        gain: getattr(s, gain) * s.nodepth_depth_gain,
        dead: getattr(s, dead) * s.nodepth_depth_dead,
        limit: getattr(s, limit) * s.nodepth_depth_max,
    }
    for axis in ("roll", "pitch", "yaw"):
        update[f"{axis}_gain"] = getattr(s, f"{axis}_gain") * s.nodepth_angular_gain
        update[f"{axis}_dead_rad"] = getattr(s, f"{axis}_dead_rad") + s.nodepth_angular_dead_rad
    return s.model_copy(update=update)


def continues(latched: HandPose, pose: HandPose) -> str:
    """Why ``pose`` cannot drive against ``latched`` ('' if it can)."""
    if pose.has_depth != latched.has_depth:
        return "the pose lost its depth" if latched.has_depth else "the pose gained depth"
    if pose.track != latched.track:
        return "the pose restarted (a jump no hand can make): Close and Open again"
    return ""


def pose_problem(frame: Frame, why: Trigger, s: ModesSettings) -> str:
    """The operator-facing reason a frame's pose cannot be latched."""
    p = frame.pose
    if why is Trigger.STALE:
        return "input too old"
    if p is None or not p.valid:
        return "no hand pose for this frame"
    if why is Trigger.LOW_QUALITY:
        if not p.has_depth and not s.no_depth:
            return "pose without depth, and no-depth driving is off (HYPERPALM_MODES_NO_DEPTH)"
        note = f": {p.note}" if p.note else ""
        return f"pose quality {p.quality:.2f} < {s.min_quality:.2f}{note}"[:150]
    return str(why)


def frame_problem(frame: Frame, now_ns: int, s: ModesSettings) -> Trigger | None:
    """``pairing.problem``, and a pose without depth while no-depth driving is off."""
    why = problem(frame, now_ns, s)
    p = frame.pose
    if why is None and p is not None and not p.has_depth and not s.no_depth:
        return Trigger.LOW_QUALITY
    return why
