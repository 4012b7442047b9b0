"""Settings of the modes service (env ``HYPERPALM_MODES_*`` or the ``[modes]`` TOML section)."""

from __future__ import annotations

from pydantic import Field, field_validator, model_validator
from pydantic_settings import SettingsConfigDict

from hyperpalm_runtime.settings import HyperpalmSettings

_AXES = {"+x", "-x", "+y", "-y", "+z", "-z"}


class ModesSettings(HyperpalmSettings):
    """Timeouts, debouncing, the camera-to-robot axes and the per-axis mapping."""

    model_config = SettingsConfigDict(env_prefix="HYPERPALM_MODES_", extra="ignore")
    toml_section = "modes"

    # --- output -----------------------------------------------------------------------
    command_ttl_ms: int = Field(default=200, gt=0, le=2000, description="TTL of active commands")
    hold_period_s: float = Field(default=0.5, gt=0.0, description="stop/hold repeat while inactive")
    hold_ttl_ms: int = Field(default=1500, gt=0, le=2000, description="TTL of stop/hold commands")
    state_period_s: float = Field(default=1.0, gt=0.0, description="ModeState repeat period")
    event_log_size: int = Field(default=200, gt=0)

    # --- input validity -----------------------------------------------------------------
    max_age_s: float = Field(default=0.15, gt=0.0, description="header stamp vs now")
    max_origin_age_s: float = Field(default=0.3, gt=0.0, description="camera capture vs now")
    min_quality: float = Field(default=0.5, ge=0.0, le=1.0, description="pose quality to drive")
    pair_wait_s: float = Field(default=0.06, ge=0.0, description="wait for the frame's pose")
    confirm_frames: int = Field(default=2, ge=1, description="frames to confirm One/Two/Three/Open")

    # --- the interlock: when an Open may engage, and when driving must stop ------------------
    min_input_hz: float = Field(
        default=15.0, ge=0.0, le=120.0, description="landmark frames per second to drive"
    )
    max_latency_ms: float = Field(
        default=150.0, gt=0.0, le=2000.0, description="camera capture to command, to drive"
    )
    unsafe_grace_s: float = Field(
        default=0.3, ge=0.0, le=5.0, description="slow or late input stops driving after this"
    )
    max_clock_offset_ms: float = Field(
        default=100.0, gt=0.0, description="operator PC and robot clocks further apart: no driving"
    )
    clock_period_s: float = Field(default=2.0, gt=0.0, description="clock offset measurement")
    robot_timeout_s: float = Field(
        default=2.0, gt=0.0, description="no safety state from the robot for this long: unready"
    )

    # --- stop timeouts while active, and disarm while armed ---------------------------------
    hand_lost_timeout_s: float = Field(default=0.25, gt=0.0, description="no hand / no input")
    gesture_none_timeout_s: float = Field(default=0.4, gt=0.0, description="None or not Open")
    low_quality_timeout_s: float = Field(default=0.25, gt=0.0)
    disarm_after_s: float = Field(default=10.0, gt=0.0, description="armed with no hand: idle")

    # --- camera -> robot: which signed camera axis is robot x (forward), y (left), z (up) ---
    robot_x_axis: str = "-z"
    robot_y_axis: str = "+x"
    robot_z_axis: str = "-y"

    # --- linear: hand displacement (m) -> walking velocity and body height -------------------
    vx_gain: float = Field(default=2.5, ge=0.0, description="(m/s) per m beyond the dead zone")
    vx_dead_m: float = Field(default=0.03, ge=0.0)
    vx_max: float = Field(default=0.3, ge=0.0, le=0.5)
    vx_slew: float = Field(default=1.0, gt=0.0, description="m/s²")
    vy_gain: float = Field(default=2.0, ge=0.0)
    vy_dead_m: float = Field(default=0.03, ge=0.0)
    vy_max: float = Field(default=0.2, ge=0.0, le=0.5)
    vy_slew: float = Field(default=1.0, gt=0.0)
    z_gain: float = Field(default=0.5, ge=0.0, description="body m per hand m")
    z_dead_m: float = Field(default=0.01, ge=0.0)
    z_max: float = Field(default=0.05, ge=0.0, le=0.1)
    z_slew: float = Field(default=0.2, gt=0.0, description="m/s")

    # --- angular: hand rotation (rad) -> body roll, pitch, yaw and turn rate ---------------
    roll_gain: float = Field(default=0.6, ge=0.0, description="body rad per hand rad")
    roll_dead_rad: float = Field(default=0.09, ge=0.0)
    roll_max: float = Field(default=0.3, ge=0.0, le=0.6)
    roll_slew: float = Field(default=1.5, gt=0.0, description="rad/s")
    pitch_gain: float = Field(default=0.6, ge=0.0)
    pitch_dead_rad: float = Field(default=0.09, ge=0.0)
    pitch_max: float = Field(default=0.3, ge=0.0, le=0.6)
    pitch_slew: float = Field(default=1.5, gt=0.0)
    yaw_gain: float = Field(default=0.6, ge=0.0)
    yaw_dead_rad: float = Field(default=0.09, ge=0.0)
    yaw_max: float = Field(default=0.3, ge=0.0, le=0.6, description="body yaw; beyond: turn")
    yaw_slew: float = Field(default=1.5, gt=0.0)
    turn_gain: float = Field(default=4.0, ge=0.0, description="(rad/s) per rad past yaw_max")
    turn_max: float = Field(default=1.0, ge=0.0, le=2.0)
    turn_slew: float = Field(default=3.0, gt=0.0, description="rad/s²")

    # --- the command preview: a ghost of where the command takes the robot ------------------
    preview: bool = Field(
        default=False,
        description="hold each engagement's command until the operator confirms it (the "
        "console's button, or Open held still); read when an Open engages",
    )
    preview_horizon_s: float = Field(
        default=1.5, ge=0.2, le=3.0, description="how far ahead a held command is predicted"
    )
    lookahead_s: float = Field(
        default=1.0,
        ge=0.0,
        le=3.0,
        description="how far ahead a live command is predicted (0: none)",
    )
    preview_period_s: float = Field(
        default=0.2, ge=0.05, le=2.0, description="how often the predicted path is published"
    )
    preview_dt_s: float = Field(
        default=0.05, ge=0.01, le=0.1, description="spacing of the predicted path's samples"
    )
    preview_still_s: float = Field(
        default=0.5, gt=0.0, le=5.0, description="Open held still this long confirms"
    )
    preview_still_m: float = Field(
        default=0.015, gt=0.0, le=0.1, description="'still': the hand stays within this of rest"
    )
    gait_params_period_s: float = Field(
        default=5.0,
        gt=0.0,
        le=60.0,
        description="how often the gait is asked for its settings, which the preview predicts "
        "with (each live change of them is followed at once)",
    )
    preview_still_rad: float = Field(
        default=0.1, gt=0.0, le=0.5, description="'still': and turns no more than this"
    )

    # --- no depth (a webcam): poses from landmarks alone drive with these changes -----------
    no_depth: bool = Field(
        default=True, description="drive on poses without depth, with the no-depth gains below"
    )
    nodepth_depth_gain: float = Field(
        default=0.4, ge=0.0, le=1.0, description="gain factor on the axis along the camera's"
    )
    nodepth_depth_dead: float = Field(
        default=1.7, ge=1.0, description="dead-zone factor on the axis along the camera's"
    )
    nodepth_depth_max: float = Field(
        default=0.5, ge=0.0, le=1.0, description="limit factor on the axis along the camera's"
    )
    nodepth_angular_gain: float = Field(default=0.8, ge=0.0, le=1.0)
    nodepth_angular_dead_rad: float = Field(
        default=0.05, ge=0.0, description="added to the rotation dead zones"
    )

    @field_validator("robot_x_axis", "robot_y_axis", "robot_z_axis")
    @classmethod
    def _signed_axis(cls, v: str) -> str:
        if v not in _AXES:
            raise ValueError(f"{v!r} is not one of {sorted(_AXES)}")
        return v

    @model_validator(mode="after")
    def _distinct_axes(self) -> ModesSettings:
        letters = {a[1] for a in (self.robot_x_axis, self.robot_y_axis, self.robot_z_axis)}
        if len(letters) != 3:
            raise ValueError("robot x, y and z must map to three different camera axes")
        return self
