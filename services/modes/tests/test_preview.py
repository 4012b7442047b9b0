"""The command preview through the bus: a previewed engagement holds the real command while the
hand sets a would-be one (shown as a predicted path) until a confirm message or Open held
still releases it; Close stops at once; without preview the path of the live command goes out."""

from __future__ import annotations

import json

import pytest

from hyperpalm_modes.testing import L, Rig
from hyperpalm_runtime.params import ParamServer
from hyperpalm_runtime.testing import apply_set
from hyperpalm_schemas import (
    BodyCommand,
    CommandPreview,
    Header,
    ModePhase,
    PreviewConfirm,
    keys,
)

FWD = (0.0, 0.0, 0.35)  # 15 cm towards the camera from the default (0, 0, 0.5)
FWD2 = (0.0, 0.0, 0.32)  # 3 cm further: a hand that is not still


def previews(rig: Rig) -> list[CommandPreview]:
    return rig.bus.messages(keys.PREVIEW)


def walking(cmds: list[BodyCommand]) -> bool:
    return any(c.vx_mps > 0.0 for c in cmds)


def unsteady(rig: Rig, frames: int) -> None:
    """Open, asking for a walk, never still: the hand moves 3 cm between frames."""
    for i in range(frames):
        rig.step(L.OPEN, pos=FWD if i % 2 else FWD2)


def confirm(rig: Rig, engagement: int, source: str = "console") -> None:
    header = Header.make(source, 1, 0)
    rig.bus.publish(
        keys.PREVIEW_CONFIRM, PreviewConfirm(header=header, confirm=True, engagement=engagement)
    )


def engaged_in_preview() -> Rig:
    rig = Rig.make(preview=True)
    rig.engage()
    unsteady(rig, 20)
    return rig


def test_preview_holds_the_real_command_and_shows_the_would_be_walk() -> None:
    rig = engaged_in_preview()
    cmds = rig.take()
    assert rig.phase is ModePhase.ACTIVE
    assert cmds and all(c.vx_mps == c.vy_mps == c.yaw_rate_rps == 0.0 for c in cmds)
    assert all((c.x_m, c.z_m, c.roll_rad) == (0.0, 0.0, 0.0) for c in cmds)  # the pose held
    shown = previews(rig)[-1]
    assert shown.holding and shown.preview and shown.engagement == 1
    assert shown.vx_mps > 0.1  # the would-be command: a walk forward
    assert shown.positions_m[-1][0] > 0.1  # ... whose path goes forward over 1.5 s
    assert shown.dt_s * (len(shown.positions_m) - 1) == pytest.approx(1.5)


def test_a_confirm_message_releases_the_command() -> None:
    rig = engaged_in_preview()
    rig.take()
    confirm(rig, engagement=1)
    unsteady(rig, 20)
    cmds = rig.take()
    assert walking(cmds)
    assert not previews(rig)[-1].holding
    assert previews(rig)[-1].positions_m[-1][0] > 0.1  # the live command's path, 1 s ahead


def test_a_confirm_for_another_engagement_releases_nothing() -> None:
    rig = engaged_in_preview()
    confirm(rig, engagement=0)  # an earlier engagement's confirm, sent late or replayed
    rig.take()
    unsteady(rig, 10)
    assert not walking(rig.take())
    assert previews(rig)[-1].holding


def test_open_held_still_releases_the_command() -> None:
    rig = engaged_in_preview()
    rig.take()
    # 40 ms a frame: 0.5 s still is 13 frames; a few more for the slew to show
    rig.hold(L.OPEN, 10, pos=FWD)
    assert not walking(rig.take())
    assert 0.2 < previews(rig)[-1].still_s < 0.5
    rig.hold(L.OPEN, 10, pos=FWD)
    assert walking(rig.take())


def test_holding_still_at_the_latch_confirms_nothing() -> None:
    """No command yet (the hand where it engaged): stillness there is no intent to move."""
    rig = Rig.make(preview=True)
    rig.engage()
    rig.hold(L.OPEN, 30)
    rig.take()
    unsteady(rig, 6)
    assert not walking(rig.take())


def test_close_stops_at_once_and_the_next_engagement_previews_again() -> None:
    rig = engaged_in_preview()
    confirm(rig, engagement=1)
    unsteady(rig, 20)
    assert walking(rig.take())
    rig.send(L.CLOSE, pose=False)
    rig.tick()
    stop = rig.take()
    assert stop and stop[0].stop and stop[0].vx_mps == 0.0
    assert rig.phase is ModePhase.ARMED
    rig.hold(L.OPEN, rig.settings.confirm_frames)
    unsteady(rig, 20)
    assert not walking(rig.take())
    assert previews(rig)[-1].holding and previews(rig)[-1].engagement == 2


def test_close_while_held_stops_without_moving() -> None:
    rig = engaged_in_preview()
    rig.send(L.CLOSE, pose=False)
    rig.tick()
    cmds = rig.take()
    assert cmds[-1].stop and not walking(cmds)
    assert rig.phase is ModePhase.ARMED
    confirm(rig, engagement=1)  # too late: the engagement it names is over
    rig.hold(L.OPEN, rig.settings.confirm_frames)
    unsteady(rig, 10)
    assert not walking(rig.take())


def test_without_preview_the_live_command_drives_and_its_path_goes_out() -> None:
    rig = Rig.make()
    rig.engage()
    unsteady(rig, 20)
    assert walking(rig.take())
    shown = previews(rig)[-1]
    assert not shown.holding and not shown.preview
    assert shown.dt_s * (len(shown.positions_m) - 1) == pytest.approx(1.0)
    assert shown.positions_m[-1][0] > shown.positions_m[0][0] + 0.1


def test_preview_switched_on_at_run_time_holds_the_next_engagement() -> None:
    rig = Rig.make()
    assert apply_set(ParamServer(rig.svc), "preview", True).ok
    assert json.loads(rig.svc.settings.model_dump_json())["preview"] is True
    rig.engage()
    unsteady(rig, 20)
    assert not walking(rig.take())
    assert previews(rig)[-1].holding
