"""The demo session file: parsing, carry-over, interpolation, errors, and the shipped session."""

from __future__ import annotations

import pytest

from hyperpalm_camera.demo_script import ScriptError, load_script, parse_script

POSES = {"three", "open", "close"}
TWO_STEPS = """
loop = false
[[steps]]
pose = "three"
seconds = 2.0
z_m = 0.6
[[steps]]
pose = "open"
seconds = 4.0
x_m = [0.0, 0.2]
yaw_deg = [10, 30]
"""


def test_ranges_interpolate_and_missing_fields_carry_over() -> None:
    script = parse_script(TWO_STEPS, POSES)
    assert script.duration_s == 6.0 and not script.loop
    assert script.at(1.0).pose == "three" and script.at(1.0).state.z_m == 0.6
    mid = script.at(4.0)
    assert mid.pose == "open" and mid.step == 1
    assert mid.state.z_m == 0.6  # carried over from step 0
    assert mid.state.x_m == pytest.approx(0.1) and mid.state.yaw_deg == pytest.approx(20.0)
    assert script.at(99.0).state.x_m == pytest.approx(0.2)  # not looping: holds the end


def test_looping_wraps_time() -> None:
    script = parse_script(TWO_STEPS.replace("loop = false", "loop = true"), POSES)
    assert script.at(7.0) == script.at(1.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[[steps]]\npose = 'wave'\nseconds = 1", "pose 'wave'"),
        ("[[steps]]\npose = 'open'\nseconds = 0", "must be > 0"),
        ("[[steps]]\npose = 'open'\nseconds = 1\nspin = 3", "unknown keys"),
        ("[[steps]]\npose = 'open'\nseconds = 1\nx_m = [1, 2, 3]", "a range is"),
        ("[[steps]]\npose = 'open'\nseconds = 1\nz_m = 0.01", "outside"),
        ("[[steps]]\npose = 'open'\nseconds = 'long'", "expected a number"),
        ("loop = true", "at least one"),
        ("steps = [", "not valid TOML"),
    ],
)
def test_malformed_scripts_say_what_is_wrong(text: str, message: str) -> None:
    with pytest.raises(ScriptError, match=message):
        parse_script(text, POSES)


def test_shipped_session_shows_each_mode_engaged_moved_and_closed() -> None:
    script = load_script(poses={"three", "open", "close", "one", "two"})
    poses = [s.pose for s in script.steps]
    assert poses[0] != "open" and script.steps[0].seconds >= 3.0  # time for the robot to stand
    # One, Two, Three in turn: each followed by open steps and then a Close.
    blocks: list[tuple[str, list[int]]] = []
    for i, pose in enumerate(poses):
        if pose in ("one", "two", "three"):
            blocks.append((pose, []))
        elif pose == "open":
            assert blocks and poses[i - 1] in ("open", blocks[-1][0]), (i, poses)
            blocks[-1][1].append(i)
    assert [b[0] for b in blocks] == ["one", "two", "three"]
    for mode, opens in blocks:
        assert poses[opens[-1] + 1] == "close", mode
        steps = [script.steps[i] for i in opens]
        changed = {
            name
            for s in steps
            for name in ("x_m", "y_m", "z_m", "roll_deg", "pitch_deg", "yaw_deg")
            if getattr(s.start, name) != getattr(s.end, name)
        }
        expected = {
            "one": {"x_m", "y_m", "z_m"},  # forward, sideways, height
            "two": {"roll_deg", "pitch_deg", "yaw_deg"},
            "three": {"z_m", "yaw_deg"},
        }[mode]
        assert changed == expected, (mode, changed)
        # The hand comes back to where it engaged before the Close: the body ends level.
        assert steps[-1].end == script.steps[opens[0]].start, mode
    assert all(0.4 <= s.start.z_m <= 0.8 and 0.4 <= s.end.z_m <= 0.8 for s in script.steps)
