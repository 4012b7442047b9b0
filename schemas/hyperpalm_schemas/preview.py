"""The command preview: where the body command would take the robot, and the operator's confirm."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, StrictBool

from hyperpalm_schemas.base import Message, Vec3
from hyperpalm_schemas.robot import JointVector

PATH_POINTS = 64
"""At most this many samples on a predicted path (1-2 s at 20-50 ms)."""
Path = Annotated[list[Vec3], Field(max_length=PATH_POINTS)]


class CommandPreview(Message):
    """The body command now in hand (held back while ``holding``) and its predicted body path.

    The path is the gait's own slews and trot run forward, in the frame of the body's heading
    and stance origin now (x forward, y left, z up, the ground at z = 0): a viewer places it at
    the measured body. ``rpy_rad[i]`` is the body's roll, pitch and heading change at
    ``positions_m[i]``, every ``dt_s`` from now.
    """

    preview: StrictBool = Field(
        description="preview mode is on: every engagement waits for a confirm"
    )
    holding: StrictBool = Field(
        description="the robot holds (zero velocity, pose held) until this engagement is confirmed"
    )
    engagement: int = Field(
        ge=0, description="which engagement this is; a confirm must name it to release it"
    )
    still_s: float = Field(
        default=0.0, ge=0.0, description="how long an Open has been held still (it confirms)"
    )
    confirm_still_s: float = Field(
        default=0.5, ge=0.0, description="holding Open still this long confirms"
    )
    vx_mps: float = Field(default=0.0, ge=-0.5, le=0.5)
    vy_mps: float = Field(default=0.0, ge=-0.5, le=0.5)
    yaw_rate_rps: float = Field(default=0.0, ge=-2.0, le=2.0)
    pose: tuple[float, float, float, float, float, float] = Field(
        default=(0.0, 0.0, 0.0, 0.0, 0.0, 0.0), description="x, y, z (m), roll, pitch, yaw (rad)"
    )
    dt_s: float = Field(gt=0.0, le=0.5)
    positions_m: Path
    rpy_rad: Path
    joints_end_rad: JointVector = Field(description="the ghost robot's joints at the path's end")


class PreviewConfirm(Message):
    """Release a previewed command. Only the operator may send it, and only on purpose.

    It names the engagement it releases (``CommandPreview.engagement``), so a confirm sent for
    an earlier engagement can never release a later one.
    """

    confirm: StrictBool = Field(description="must be true; a confirm is never implied")
    engagement: int = Field(ge=0)
