"""The pipeline benchmark: stage matching on a scripted recording, the runner features it
relies on, and (integration, slow) a short real run that must report every stage."""

from __future__ import annotations

import csv
import dataclasses
import math
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from hyperpalm_runtime import MemoryBus
from hyperpalm_schemas import HandLandmarks, Header, JointTargets, Message, keys
from hyperpalm_schemas.samples import topic_examples
from hyperpalm_tools.bench import PIPELINE, preemption_from, steal_percent, summarise, tree_cpu_s
from hyperpalm_tools.bench_collect import Collector, HealthSample, Recording, Seen
from hyperpalm_tools.bench_floor import HOP_NAMES, floor_latencies_ms
from hyperpalm_tools.bench_format import json_safe, render_markdown, render_text
from hyperpalm_tools.bench_report import (
    STAGES,
    backlog,
    dist,
    frame_latencies,
    queue_depths,
    slowest_frames,
    write_frames_csv,
)

MS = 1_000_000


def scripted(frames: int = 60, growth_ms: float = 0.0) -> Recording:
    """Frames every 33 ms through every stage with known delays (ms after capture)."""
    rec = Recording()
    t0 = 1_000_000 * MS
    for i in range(frames):
        o = t0 + i * 33 * MS
        extra = int(growth_ms * i * MS)

        def at(ms: float, o: int = o, extra: int = extra) -> int:
            return o + int(ms * MS) + extra

        seq = 2 * i + 1
        rec.seen[keys.COLOR.name].append(Seen(at(2), o, o, seq))
        if i % 10 != 9:  # every tenth frame is dropped by the gesture service
            rec.seen[keys.LANDMARKS.name].append(Seen(0, at(25), o, i, seq, 20.0))
            rec.seen[keys.GESTURE.name].append(Seen(0, at(26), o, i, seq, 20.5))
            rec.seen[keys.HAND_POSE.name].append(Seen(0, at(27), o, i, seq, 1.0))
            rec.seen[keys.BODY_COMMAND.name].append(Seen(0, at(28), o, i))
            rec.seen[keys.BODY_COMMAND.name].append(Seen(0, at(40), o, i))  # repeated origin
            rec.seen[keys.JOINT_TARGETS.name].append(Seen(0, at(29), o, i))
            rec.seen[keys.JOINT_STATES.name].append(Seen(0, at(33), o, i))
    for s in range(12):
        for name, cpu in (("gesture", 0.5), ("gait", 0.1)):
            rec.health[name].append(
                HealthSample(t0 + s * 1000 * MS, cpu * s, 0.05, 0.4, 100.0, s * 100, 0.3, "")
            )
    return rec


def test_stages_are_differences_of_consecutive_stages_for_the_same_frame() -> None:
    lat = frame_latencies(scripted())
    expect = {
        "camera → bus": 2.0,
        "camera → gesture": 5.0,
        "  queued behind MediaPipe": 3.0,
        "landmarks (MediaPipe)": 20.0,
        "classification": 1.0,
        "  MLP + filter": 0.5,
        "pose": 2.0,
        "  estimator": 1.0,
        "modes": 1.0,  # from the later of gesture and pose, to the first command
        "gait tick": 1.0,
        "servo write": 4.0,
        "end to end → joint targets": 29.0,
        "end to end → servo write": 33.0,
        "all but MediaPipe": 9.0,
    }
    assert set(expect) == {name for name, _ in STAGES}
    for name, value in expect.items():
        values = [v for _, v in lat[name]]
        assert values and all(v == pytest.approx(value) for v in values), name


def test_report_counts_drops_cpu_and_judges_goals() -> None:
    rec = scripted()
    start, stop = 1_000_000 * MS, 1_000_000 * MS + 2 * 10**9
    floor = dist([4.0] * 50 + [5.0] * 50)  # p99 5 ms
    report = summarise(rec, start, stop, 30.0, {"router": 1.0}, floor=floor)
    assert report["frames"]["camera"] == 60 - 1  # the last frame came after the last landmarks
    assert report["frames"]["dropped"] == 5
    assert report["cpu_pct_of_one_core"]["gesture"] == pytest.approx(50.0)
    assert report["cpu_pct_of_one_core"]["gait"] == pytest.approx(10.0)
    # 5 of 59 frames lost > 1 %; e2e 29 ms <= 20 + 3 x 5; all but MediaPipe 9 ms <= 2 x 5;
    # gait lateness 0.4 ms
    assert [g["pass"] for g in report["goals"]] == [False, True, True, True]
    assert not report["backlog"]["growing"]
    text, md = render_text(report | _machine()), render_markdown(report | _machine())
    for name, _ in STAGES:
        assert name in text and name.strip() in md
    assert "FAIL  ≤ 1 % of captures lost" in text
    tight = summarise(rec, start, stop, 30.0, {}, floor=dist([4.0] * 100))  # 9 > 2 x 4; 29 <= 32
    assert [g["pass"] for g in tight["goals"]] == [False, True, False, True]
    unmeasured = summarise(rec, start, stop, 30.0, {})  # no floor: the relative goals fail
    assert [g["pass"] for g in unmeasured["goals"]] == [False, False, False, True]


def test_report_names_the_services_over_their_cpu_budget() -> None:
    rec = scripted()
    start, stop = 1_000_000 * MS, 1_000_000 * MS + 2 * 10**9
    report = summarise(rec, start, stop, 30.0, {"console": 40.0}, floor=dist([4.0] * 100))
    budget = report["cpu_budget"]
    assert budget["services"]["gesture"]["pct"] == pytest.approx(50.0)
    assert budget["over"] == ["console"]  # gesture 50 and gait 10 are within theirs
    assert "over budget: console" in render_text(report | _machine())
    slow = summarise(rec, start, stop, 15.0, {}, floor=dist([4.0] * 100))
    assert slow["cpu_budget"]["services"]["gesture"]["budget_pct"] < 50.0  # halved with the fps
    assert "gesture" in slow["cpu_budget"]["over"]


def test_captures_skipped_at_the_source_count_as_lost() -> None:
    rec = scripted()
    t0 = 1_000_000 * MS
    for s in range(3):
        detail = f"demo: {100 + s} frames, 0 dropped, {10 * s} skipped at source (landmarker busy)"
        rec.health["camera"].append(
            HealthSample(t0 + s * 10**9, 0.1, 0.0, 0.0, 0.0, s, 0.0, detail)
        )
    fr = summarise(rec, t0, t0 + 2 * 10**9, 30.0, {})["frames"]
    assert fr["skipped_at_source"] == 20 and fr["camera_grab_overwrites"] == 0
    assert fr["lost_pct"] == pytest.approx(100.0 * (5 + 20) / (59 + 20))


def test_one_core_adds_a_goal_of_three_frame_intervals_and_no_backlog() -> None:
    start, stop = 1_000_000 * MS, 1_000_000 * MS + 2 * 10**9
    steady = summarise(scripted(), start, stop, 30.0, {}, one_core=True)
    assert steady["goals"][-1]["goal"].startswith("one core")
    assert steady["goals"][-1]["pass"]  # 29 ms end to end < 3 x 33 ms, steady
    growing = summarise(scripted(growth_ms=2.0), start, stop, 30.0, {}, one_core=True)
    assert not growing["goals"][-1]["pass"]  # 2 ms a frame: a backlog and > 100 ms at the end
    assert len(summarise(scripted(), start, stop, 30.0, {})["goals"]) == 4


def test_tree_cpu_counts_a_grandchild_that_the_child_started() -> None:
    burn = "import time\nwhile time.process_time() < 0.6: pass"
    parent = subprocess.Popen(
        [sys.executable, "-c",
         "import subprocess, sys, time\n"
         f"p = subprocess.Popen([sys.executable, '-c', {burn!r}])\n"
         "print(p.pid, flush=True)\n"
         "p.wait()\n"
         "print('reaped', flush=True)\n"
         "time.sleep(60)"],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        assert parent.stdout is not None
        grandchild = int(parent.stdout.readline())
        assert grandchild > 0
        assert parent.stdout.readline().strip() == "reaped"
        assert tree_cpu_s(parent.pid) >= 0.55  # the reaped grandchild's CPU, via cutime
    finally:
        parent.kill()
        parent.wait()


def test_queue_depth_counts_newer_frames_already_out_and_grows_with_a_backlog() -> None:
    steady = queue_depths(scripted())["camera → gesture"]
    assert steady["max"] == 0  # landmarks out 25 ms after capture: the next frame is at 33 ms
    grow = queue_depths(scripted(growth_ms=2.0))["camera → gesture"]
    # 2 ms more per frame: the last landmarks come 25 + 118 ms after their capture, when four
    # newer frames have been captured
    assert grow["max"] == 4 and grow["second_half_mean"] > grow["first_half_mean"] + 1
    assert queue_depths(Recording())["modes → gait"]["n"] == 0


def test_growing_latency_is_a_backlog() -> None:
    lat = frame_latencies(scripted(growth_ms=1.0))  # a frame interval more every 33 frames
    points = lat["end to end → joint targets"]
    assert backlog(points, span_s=2.0, frame_interval_ms=33.0)["growing"]
    assert not backlog(frame_latencies(scripted())["end to end → joint targets"], 2.0)["growing"]
    # The demo loop's ups and downs over 2.9 loops fit a small slope either way: not a queue.
    wavy = [(i * 33 * MS, 25.0 - 12.0 * math.sin(2 * math.pi * i / 636)) for i in range(1818)]
    assert backlog(wavy, span_s=60.0)["rise_over_run_ms"] > 5.0
    assert not backlog(wavy, span_s=60.0, frame_interval_ms=33.3)["growing"]


def test_json_safe_replaces_nan() -> None:
    assert json_safe({"a": [float("nan"), 1.0], "b": {"c": float("inf")}}) == {
        "a": [None, 1.0],
        "b": {"c": None},
    }


def test_collector_records_headers_of_real_payloads() -> None:
    bus = MemoryBus()
    col = Collector(bus)
    msgs = [m for _topic, m in topic_examples()]
    for m in msgs:  # before start(): only heard
        bus.put_raw(_key(m), _encode(m))
    col.start()
    for m in msgs:
        bus.put_raw(_key(m), _encode(m))
    bus.put_raw(keys.ESTOP.key("hp1"), b"junk")
    rec = col.stop()
    assert rec.undecodable == 1
    heard = {name for name, items in rec.seen.items() if items} | (
        {keys.HEALTH.name} if rec.health else set()
    )
    assert heard == col.heard()
    assert keys.COLOR.name in heard and keys.DEPTH.name not in heard, "depth is never received"
    lm = rec.seen[keys.LANDMARKS.name][0]
    sample = next(m for m in msgs if isinstance(m, HandLandmarks))
    assert lm.origin_ns == sample.header.origin_stamp_ns
    assert lm.frame_seq == sample.frame_seq


@pytest.mark.integration
@pytest.mark.slow
def test_short_bench_reports_every_stage_with_finite_numbers(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from hyperpalm_tools.bench import run_bench

    # The test checks the report's shape; the interlock's rate and latency bounds would keep
    # modes from driving at all on a loaded machine, leaving the robot stages empty.
    monkeypatch.setenv("HYPERPALM_MODES_MIN_INPUT_HZ", "4")
    monkeypatch.setenv("HYPERPALM_MODES_MAX_LATENCY_MS", "600")
    # 45 s covers the demo session's first two engagements (One's Open ~7 s in, Two's ~26 s):
    # the first may come before the robot has stood up, and the interlock then waits for the
    # next Open edge.
    report = run_bench(duration_s=45.0, fps=30.0, warmup_s=3.0, floor_s=5.0)
    assert not report["dead_services"], report["log"]
    floor = report["floor"]
    assert floor["n"] >= 100, "the relay chain delivered frames at the camera's rate"
    # Only the shape of the numbers is checked here: how the floor compares with the pipeline
    # depends on the machine's load, which is the benchmark's business, not a test's.
    assert math.isfinite(floor["p99"]) and 0.0 < floor["p50"] <= floor["p99"]
    by_hop = floor["by_hop"]
    assert [h["hop"] for h in by_hop] == list(HOP_NAMES)
    assert all(h["n"] >= 100 and 0.0 < h["p50"] <= h["p99"] for h in by_hop)
    assert sum(h["p50"] for h in by_hop) <= 1.5 * floor["p99"]  # the hops add up to the chain
    for name, _ in STAGES:
        d = report["stages"][name]
        assert d["n"] > 0, name
        assert all(math.isfinite(d[k]) for k in ("p50", "p95", "p99")), name
    for name, pct in report["cpu_pct_of_one_core"].items():
        assert math.isfinite(pct) and pct >= 0.0, name
    assert report["frames"]["camera"] > 0
    assert math.isfinite(report["backlog"]["slope_ms_per_min"])
    assert math.isfinite(report["loop_jitter"]["gait"]["late_p99_ms"])
    assert len(report["goals"]) == 4 and all(isinstance(g["pass"], bool) for g in report["goals"])
    markdown = render_markdown(report)
    assert "end to end → joint targets" in markdown and "transport floor" in markdown
    assert "floor by hop" in markdown
    placed = report["cpus_by_service"]
    assert set(placed) == set(PIPELINE)
    allowed = sorted(os.sched_getaffinity(0))
    if len(allowed) >= 2:  # the landmarker's CPU; pose and modes wherever the scheduler says
        assert len(placed["gesture"]) == 1
        assert placed["pose"] == placed["modes"] == allowed
        for name in ("camera", "gait", "servo_bridge"):
            assert placed[name] and not set(placed[name]) & set(placed["gesture"]), name
        assert "CPUs by service" in markdown


@pytest.mark.integration
@pytest.mark.slow
def test_bench_with_the_console_keeps_the_page_open_and_counts_its_cpu() -> None:
    pytest.importorskip("playwright.sync_api", reason="the console's test extra")
    from hyperpalm_console.browser import chromium_path
    from hyperpalm_tools.bench import run_bench

    if not chromium_path().is_file():
        pytest.skip(f"no Chromium at {chromium_path()}")
    report = run_bench(duration_s=8.0, fps=30.0, warmup_s=2.0, floor_s=0.0, console=True)
    assert not report["dead_services"], report["log"]
    cpu = report["cpu_pct_of_one_core"]
    assert "console" in cpu and cpu["console browser"] > 0.0, cpu  # Chromium did work
    page = report["console_page"]
    assert page["frames_shown"]["hand"] > 0, page  # the page was live and got hand frames
    assert "console page" in render_text(report)


def _machine() -> dict[str, object]:
    return {
        "machine": {
            "nproc": 2,
            "cpu_model": "test",
            "python": "3",
            "loadavg_before": [0.0, 0.0, 0.0],
            "loadavg_after": [0.0, 0.0, 0.0],
        },
        "started_utc": "now",
    }


def _key(m: object) -> str:
    topic = next(t for t in keys.TOPICS if t.message is type(m))
    return topic.key("hp1", **dict.fromkeys(topic.params, "svc"))


def _encode(m: Message) -> bytes:
    from hyperpalm_schemas import encode

    return encode(m)


def test_floor_counts_each_frame_once_from_its_first_joint_targets() -> None:
    def targets(origin: int, stamp: int) -> JointTargets:
        header = Header(source="floor-relay4", seq=1, stamp_ns=stamp, origin_stamp_ns=origin)
        return JointTargets(header=header, positions_rad=[0.0] * 12, commander="floor")

    ms = 1_000_000
    got = floor_latencies_ms(
        [targets(10 * ms, 16 * ms), targets(10 * ms, 26 * ms), targets(0, 30 * ms),
         targets(40 * ms, 45 * ms)]
    )  # fmt: skip
    assert sorted(got) == [5.0, 6.0], "repeats and frame-less targets do not count"


def test_the_floor_splits_into_its_hops_for_frames_that_reached_the_end() -> None:
    from hyperpalm_schemas.samples import examples
    from hyperpalm_tools.bench_floor import CHAIN, hop_latencies_ms

    ms = 1_000_000
    protos = [next(m for m in examples() if type(m) is t.message) for t in CHAIN[1:]]

    def at(i: int, origin: int, stamp_ms: float) -> Any:
        header = Header(source="r", seq=1, stamp_ns=int(stamp_ms * ms), origin_stamp_ns=origin)
        return protos[i].model_copy(update={"header": header})

    a, b = 100 * ms, 200 * ms  # b never reaches the joint targets
    msgs = [
        [at(0, a, 102.0), at(0, a, 103.0), at(0, b, 201.0)],  # a repeat: the first counts
        [at(1, a, 103.0), at(1, b, 202.0)],
        [at(2, a, 103.5)],
        [at(3, a, 104.5)],
    ]
    hops = hop_latencies_ms(msgs)
    assert len(hops) == len(HOP_NAMES) == len(CHAIN) - 1
    assert hops == [[2.0], [1.0], [0.5], [1.0]]
    assert sum(h[0] for h in hops) == floor_latencies_ms(msgs[-1])[0]


def test_the_preemption_model_comes_from_the_command_line_then_the_build_config() -> None:
    dynamic_none = "CONFIG_PREEMPT_BUILD=y\nCONFIG_PREEMPT_NONE=y\nCONFIG_PREEMPT_DYNAMIC=y\n"
    assert preemption_from("console=ttyS0 quiet", dynamic_none) == "none"
    assert preemption_from("quiet preempt=full", dynamic_none) == "full"
    assert preemption_from("", "CONFIG_PREEMPT=y\n# CONFIG_PREEMPT_NONE is not set\n") == "full"
    assert preemption_from("", "CONFIG_PREEMPT_RT=y\nCONFIG_PREEMPT=y\n") == "rt"
    assert preemption_from("", "") == "unknown"


def test_steal_is_the_share_of_cpu_time_the_hypervisor_kept() -> None:
    before = [100, 0, 50, 800, 0, 0, 0, 50]
    after = [150, 0, 60, 900, 0, 0, 0, 80]  # 30 of 190 jiffies stolen
    assert steal_percent(before, after) == 100.0 * 30 / 190
    assert math.isnan(steal_percent([], after))


def test_slowest_frames_name_the_part_that_made_them_slow() -> None:
    rec = scripted(frames=200)
    slow_origins = set()
    for i, pose in enumerate(rec.seen[keys.HAND_POSE.name]):
        if i % 40 == 7:  # a pose 12 ms late, and everything after it with it
            slow_origins.add(pose.origin_ns)
    for name in (keys.HAND_POSE.name, keys.BODY_COMMAND.name, keys.JOINT_TARGETS.name):
        rec.seen[name] = [
            dataclasses.replace(s, stamp_ns=s.stamp_ns + 12 * MS)
            if s.origin_ns in slow_origins
            else s
            for s in rec.seen[name]
        ]
    out = slowest_frames(frame_latencies(rec))
    slow, mid = out["slowest"], out["median"]
    assert slow["n"] == 5 and slow["from_ms"] == pytest.approx(21.0)
    assert slow["parts_ms"] == pytest.approx(
        {"camera → gesture": 5.0, "later of gesture/pose": 14.0, "modes": 1.0, "gait tick": 1.0}
    )
    assert sum(slow["parts_ms"].values()) == pytest.approx(slow["total_ms"])
    assert slow["pose_later_pct"] == 100.0
    assert mid["total_ms"] == pytest.approx(9.0)
    assert slowest_frames(frame_latencies(scripted(frames=5))) == {}


def test_frames_csv_has_one_row_per_capture_with_every_stage(tmp_path: Path) -> None:
    path = tmp_path / "frames.csv"
    write_frames_csv(frame_latencies(scripted(frames=20)), path)
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 20  # the two dropped frames still reached the bench's colour stage
    assert float(rows[0]["all but MediaPipe"]) == pytest.approx(9.0)
    assert rows[9]["landmarks (MediaPipe)"] == "" and rows[9]["camera → bus"] != ""
    assert int(rows[1]["capture_stamp_ns"]) - int(rows[0]["capture_stamp_ns"]) == 33 * MS


def test_engagements_count_each_transition_once_and_group_stops_by_reason() -> None:
    from hyperpalm_schemas import ModeState
    from hyperpalm_schemas.control import ControlMode, GestureLabel, ModePhase
    from hyperpalm_tools.bench_report import engagements

    bus = MemoryBus()
    col = Collector(bus)
    col.start()
    script = [  # (phase, reason, transitions); repeats of one state come periodically
        (ModePhase.ARMED, "One: linear armed", 1),
        (ModePhase.ACTIVE, "Open: linear engaged", 2),
        (ModePhase.ACTIVE, "Open: linear engaged", 2),
        (ModePhase.ARMED, "Close: stopped", 3),
        (ModePhase.ACTIVE, "Open: linear engaged", 4),
        (ModePhase.ARMED, "stopped: low_quality too long (pose quality 0.20 < 0.50)", 5),
        (ModePhase.ARMED, "stopped: low_quality too long (pose quality 0.20 < 0.50)", 5),
        (ModePhase.ACTIVE, "Open: linear engaged", 6),
        (ModePhase.ARMED, "stopped: low_quality too long (pose quality 0.31 < 0.50)", 7),
    ]
    for seq, (phase, reason, transitions) in enumerate(script, 1):
        msg = ModeState(
            header=Header.make("modes", seq),
            mode=ControlMode.LINEAR,
            phase=phase,
            active=phase is ModePhase.ACTIVE,
            last_gesture=GestureLabel.NONE,
            reason=reason,
            transitions=transitions,
        )
        bus.put_raw(_key(msg), _encode(msg))
    out = engagements(col.stop())
    assert out["engaged"] == 3
    low = out["stops"]["stopped: low_quality too long"]
    assert low["count"] == 2 and len(low["drove_s"]) == 2
    assert low["example"].startswith("stopped: low_quality too long (pose quality 0.20")
    assert out["stops"]["Close: stopped"]["count"] == 1
    rec = scripted()
    report = summarise(rec, 1_000_000 * MS, 1_000_000 * MS + 2 * 10**9, 30.0, {}) | _machine()
    text = render_text(report | {"engagements": out})
    assert "3 engaged; stops: 1 × 'Close: stopped'" in text


def test_pose_notes_count_why_poses_could_not_drive_and_the_longest_run() -> None:
    from hyperpalm_schemas import HandPose
    from hyperpalm_tools.bench_report import pose_notes

    bus = MemoryBus()
    col = Collector(bus)
    col.start()
    hidden, jump = "palm hidden or off the landmarks' geometry", "jump: not a motion"
    # (valid, quality, has_depth, note) per frame, 33 ms apart; sent out of order below
    frames = [
        (True, 0.9, True, ""),
        (True, 0.3, True, hidden),
        (True, 0.3, True, hidden),
        (True, 0.3, True, jump),
        (True, 0.9, True, ""),
        (False, 0.0, False, ""),
        (True, 0.3, True, hidden),
        (True, 0.6, False, ""),
    ]
    order = [0, 2, 1, 3, 4, 5, 7, 6]  # arrival order: the estimate's origin stamps decide runs
    for seq, i in enumerate(order, 1):
        valid, quality, has_depth, note = frames[i]
        msg = HandPose(
            header=Header.make("pose", seq, origin_stamp_ns=(1 + i) * 33 * MS),
            frame_seq=i,
            valid=valid,
            quality=quality,
            has_depth=has_depth,
            note=note,
        )
        bus.put_raw(_key(msg), _encode(msg))
    out = pose_notes(col.stop().poses)
    assert out["valid"] == 7 and out["with_depth"] == 6 and out["noted"] == 4
    assert out["by_note"] == {hidden: 3, jump: 1}
    assert out["longest_run"] == 3 and out["longest_run_ms"] == pytest.approx(66.0)
    rec = scripted()
    report = summarise(rec, 1_000_000 * MS, 1_000_000 * MS + 2 * 10**9, 30.0, {}) | _machine()
    text = render_text(report | {"pose_notes": out})
    assert f"7 valid (6 with depth), 4 not to drive: 3 × {hidden!r}" in text
    assert "longest run 3 frames (66.0 ms)" in text
