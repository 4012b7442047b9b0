"""Hand perception messages: landmarks, gesture and 6D pose."""

from __future__ import annotations

import math
from enum import StrEnum
from typing import Annotated, Literal

from pydantic import Field, StrictBool, field_validator, model_validator

from hyperpalm_schemas.base import Message, Unit, Vec3

NUM_LANDMARKS = 21

Landmarks = Annotated[
    list[tuple[float, float, float]],
    Field(min_length=NUM_LANDMARKS, max_length=NUM_LANDMARKS),
]


class GestureLabel(StrEnum):
    """The paper's five gestures, and None for anything else."""

    ONE = "One"
    TWO = "Two"
    THREE = "Three"
    OPEN = "Open"
    CLOSE = "Close"
    NONE = "None"


GESTURES: tuple[GestureLabel, ...] = (
    GestureLabel.ONE,
    GestureLabel.TWO,
    GestureLabel.THREE,
    GestureLabel.OPEN,
    GestureLabel.CLOSE,
)
"""The classifier's output classes, in model order."""


class HandLandmarks(Message):
    """One hand (or none) found in a colour frame."""

    frame_seq: int = Field(ge=0)
    image_width: int = Field(gt=0)
    image_height: int = Field(gt=0)
    detected: StrictBool
    points_px: Landmarks | None = Field(
        default=None, description="21 x (x px right, y px down, MediaPipe relative z)"
    )
    world_m: Landmarks | None = Field(
        default=None, description="MediaPipe world landmarks, metres, origin near the hand centre"
    )
    handedness: Literal["Left", "Right"] | None = None
    score: Unit = 0.0
    processing_ms: float = Field(default=0.0, ge=0.0)

    @model_validator(mode="after")
    def _present_iff_detected(self) -> HandLandmarks:
        if self.detected and self.points_px is None:
            raise ValueError("a detected hand needs points_px")
        if not self.detected and self.points_px is not None:
            raise ValueError("no hand, so no points")
        return self


class Gesture(Message):
    """The classified gesture of the frame, after the stability filter."""

    frame_seq: int = Field(ge=0)
    label: GestureLabel
    raw_label: GestureLabel = Field(description="this frame's label before the stability filter")
    confidence: Unit
    probabilities: dict[GestureLabel, Unit] = Field(default_factory=dict)
    hand_present: StrictBool
    processing_ms: float = Field(default=0.0, ge=0.0)


class EnrolPrompt(Message):
    """A step of ``hyperpalm enrol``: what the operator should show, and how far it got."""

    profile: str = Field(min_length=1, max_length=64)
    step: int = Field(ge=0, description="0-based step; steps == step on the final message")
    steps: int = Field(gt=0)
    label: GestureLabel = Field(description="the shape asked for; None = any other hand shape")
    instruction: str = Field(max_length=200)
    state: Literal["get_ready", "recording", "fitting", "done", "failed"]
    progress: Unit = Field(description="share of this step's recording time gone")
    samples: int = Field(default=0, ge=0, description="hands recorded in this step so far")


class HandPose(Message):
    """The hand's 6D pose in the camera frame (x right, y down, z forward)."""

    frame_seq: int = Field(ge=0)
    valid: StrictBool
    position_m: Vec3 = (0.0, 0.0, 0.0)
    quaternion_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    euler_deg: Vec3 = Field(default=(0.0, 0.0, 0.0), description="roll, pitch, yaw")
    quality: Unit = 0.0
    has_depth: StrictBool = False
    method: str = Field(default="robust", max_length=32)
    processing_ms: float = Field(default=0.0, ge=0.0)
    track: int = Field(
        default=0,
        ge=0,
        description="continuity: changes when the estimate restarts (a new hand, or poses that "
        "could not have followed the earlier ones); motion across a change is not the hand's",
    )
    note: str = Field(
        default="",
        max_length=80,
        description="why the quality is low: no depth, palm hidden, a jump no hand can make",
    )

    @field_validator("quaternion_wxyz")
    @classmethod
    def _unit_quaternion(cls, q: tuple[float, float, float, float]) -> tuple[float, ...]:
        norm = math.sqrt(sum(c * c for c in q))
        if abs(norm - 1.0) > 1e-3:
            raise ValueError(f"quaternion norm {norm:.4f} is not 1")
        return q

    @field_validator("position_m")
    @classmethod
    def _in_reach(cls, p: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(abs(c) > 10.0 for c in p):
            raise ValueError("position beyond 10 m")
        return p

    @field_validator("euler_deg")
    @classmethod
    def _angles(cls, e: tuple[float, float, float]) -> tuple[float, float, float]:
        if any(abs(c) > 180.0 for c in e):
            raise ValueError("Euler angles are within ±180°")
        return e
