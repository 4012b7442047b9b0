"""Gesture service settings (env ``HYPERPALM_GESTURE_*`` or TOML section ``[gesture]``)."""

from __future__ import annotations

from pathlib import Path

from pydantic import Field
from pydantic_settings import SettingsConfigDict

from hyperpalm_gesture.classifier import DEFAULT_MODEL, DEFAULT_THRESHOLD
from hyperpalm_runtime.settings import HyperpalmSettings


class GestureSettings(HyperpalmSettings):
    """Models, thresholds and the stability filter."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_GESTURE_", extra="ignore")
    toml_section = "gesture"

    task_path: Path | None = Field(
        default=None,
        description="HandLandmarker .task file; default ~/.cache/hyperpalm/hand_landmarker.task",
    )
    model_path: Path = Field(default=DEFAULT_MODEL, description="gesture MLP .onnx (+ .json)")
    threshold: float = Field(
        default=DEFAULT_THRESHOLD, ge=0.0, le=1.0, description="top probability below -> None"
    )
    stability_frames: int = Field(
        default=3, ge=1, le=30, description="frames a label must hold before it is published"
    )
    max_hands: int = Field(default=1, ge=1, le=4, description="hands the landmarker looks for")
    min_detection_confidence: float = Field(default=0.5, ge=0.0, le=1.0)
    min_presence_confidence: float = Field(default=0.5, ge=0.0, le=1.0)
    min_tracking_confidence: float = Field(default=0.5, ge=0.0, le=1.0)
    pad_to: int = Field(
        default=0, ge=0, le=4096, description="pad frames smaller than this (px) before detection"
    )
    threads: int = Field(default=1, ge=1, le=8, description="onnxruntime threads")
    nice: int = Field(
        default=-5,
        ge=-20,
        le=19,
        description="added to the process's niceness at start, every thread (as nice -n; "
        "negative needs root or CAP_SYS_NICE, else ignored): MediaPipe is preferred over "
        "ordinary work such as the operator's browser, while every real-time loop preempts it",
    )
    realtime_priority: int = Field(
        default=5,
        ge=0,
        le=7,
        description="SCHED_FIFO priority for all its threads (MediaPipe's graph included) where "
        "permitted, below every other real-time loop (camera 8): MediaPipe then runs at its cost "
        "alone however busy the machine (a browser, other work); 0 = ordinary, at `nice`",
    )
    profile: str | None = Field(
        default=None,
        description="a user's gesture profile from `hyperpalm enrol` (name or .npz path)",
    )
