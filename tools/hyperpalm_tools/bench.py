"""``hyperpalm bench``: the whole pipeline on the demo source, timed per stage and end to end.

Starts its own router on a free port (a running demo is not disturbed), the demo pipeline as
separate processes, and a listener on every key; after a warm-up it records for ``duration``
seconds, then reports latency percentiles, CPU per service, dropped frames, backlog, loop
jitter and the goals with PASS/FAIL.
"""

from __future__ import annotations

import argparse
import contextlib
import gzip
import json
import os
import platform
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import keys
from hyperpalm_tools import bench_floor
from hyperpalm_tools import bench_report as br
from hyperpalm_tools.bench_collect import Collector, Recording
from hyperpalm_tools.bench_format import json_safe, render_markdown, render_text
from hyperpalm_tools.launcher import Launcher, by_name, installed, port_open

PIPELINE = ("camera", "gesture", "pose", "modes", "gait", "servo_bridge")
READY_TOPICS = (keys.LANDMARKS.name, keys.JOINT_TARGETS.name, keys.JOINT_STATES.name)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def preemption_from(cmdline: str, config: str) -> str:
    """The kernel's preemption model from its command line and build config: none, voluntary,
    full, rt (or what ``preempt=`` names), "unknown" if neither says."""
    for arg in cmdline.split():
        if arg.startswith("preempt="):
            return arg.split("=", 1)[1]
    lines = set(config.splitlines())
    for option, model in (
        ("CONFIG_PREEMPT_RT=y", "rt"),
        ("CONFIG_PREEMPT=y", "full"),
        ("CONFIG_PREEMPT_VOLUNTARY=y", "voluntary"),
        ("CONFIG_PREEMPT_NONE=y", "none"),
    ):
        if option in lines:
            return model
    return "unknown"


def preemption_model() -> str:
    """This kernel's preemption model, which bounds how long a SCHED_FIFO loop can wait for a
    CPU whose task is inside kernel code."""
    cmdline = config = ""
    with contextlib.suppress(OSError):
        cmdline = Path("/proc/cmdline").read_text()
    try:
        config = gzip.decompress(Path("/proc/config.gz").read_bytes()).decode()
    except OSError:
        with contextlib.suppress(OSError):
            config = Path(f"/boot/config-{platform.release()}").read_text()
    return preemption_from(cmdline, config)


def machine() -> dict[str, Any]:
    """What the numbers were measured on."""
    model = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "nproc": os.cpu_count(),
        "cpu_model": model or platform.processor(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "preemption": preemption_model(),
    }


def cpu_times() -> list[int]:
    """The machine's CPU time counters (user … steal), from /proc/stat's first line."""
    try:
        return [int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:9]]
    except (OSError, ValueError):
        return []


def steal_percent(before: list[int], after: list[int]) -> float:
    """Share of the CPU time between two ``cpu_times`` the hypervisor gave to other guests."""
    if len(before) < 8 or len(after) < 8:
        return float("nan")
    total = sum(after) - sum(before)
    return 100.0 * (after[7] - before[7]) / total if total > 0 else float("nan")


def proc_cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process, from /proc (NaN if gone)."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return float("nan")


def tree_cpu_s(root: int) -> float:
    """User + system CPU seconds of a process and all its live descendants (a browser: its
    driver, Chromium and the renderers, which Playwright starts in their own process group),
    from /proc; descendants that exited count once their parent reaps them."""
    stats: dict[int, tuple[int, float]] = {}
    tick = os.sysconf("SC_CLK_TCK")
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            cpu = sum(int(f) for f in fields[11:15]) / tick  # utime stime cutime cstime
            stats[int(stat.parent.name)] = (int(fields[1]), cpu)
        except (OSError, IndexError, ValueError):
            continue
    children: dict[int, list[int]] = {}
    for pid, (ppid, _) in stats.items():
        children.setdefault(ppid, []).append(pid)
    total, todo = 0.0, [root]
    while todo:
        pid = todo.pop()
        total += stats.get(pid, (0, 0.0))[1]
        todo.extend(children.get(pid, []))
    return total


def cpus_of(pids: dict[str, int]) -> dict[str, list[int]]:
    """The CPUs each process may run on (its main thread's affinity: ``run_service`` pins
    every thread alike, ``hyperpalm_runtime.placement``); a process gone is left out."""
    found = {}
    for name, pid in pids.items():
        with contextlib.suppress(OSError):
            found[name] = sorted(os.sched_getaffinity(pid))
    return found


def pinning(one_core: bool) -> dict[str, list[str]]:
    """``taskset`` prefixes by side for ``--one-core``: the operator side (and the router and
    console) on CPU 0, the robot side and the bench's own listener on CPU 1 (a stand-in for
    the Jetson). Empty prefixes without it."""
    if not one_core:
        return {"operator": [], "robot": []}
    if (os.cpu_count() or 1) < 2:
        raise RuntimeError("--one-core needs a machine with at least 2 CPUs (one per side)")
    return {"operator": ["taskset", "-c", "0"], "robot": ["taskset", "-c", "1"]}


def summarise(
    rec: Recording,
    start_ns: int,
    stop_ns: int,
    fps: float,
    extra_cpu: dict[str, float],
    services: tuple[str, ...] = PIPELINE,
    one_core: bool = False,
    floor: dict[str, float] | None = None,
) -> dict[str, Any]:
    """The report: stages, CPU, frames, backlog, loop jitter, MediaPipe's share and goals
    (those relative to the transport floor need ``floor``, its ``bench_report.dist``)."""
    lat = br.frame_latencies(rec)
    stages: dict[str, dict[str, Any]] = {
        name: {**br.dist(v for _, v in lat[name]), "what": what} for name, what in br.STAGES
    }
    span_s = (stop_ns - start_ns) / 1e9
    # End to end when modes drove often enough for a fit; on a loaded machine the interlock may
    # refuse most engagements, and the camera -> gesture chain (every frame) shows a backlog too.
    chain = "end to end → joint targets"
    if len(lat[chain]) < br.MIN_FIT_POINTS:
        chain = "camera → gesture"
    back = {**br.backlog(lat[chain], span_s, 1000.0 / fps), "chain": chain}
    cpu = {name: br.cpu_percent(rec.health.get(name, [])) for name in services}
    cpu.update(extra_cpu)
    jitter = {n: br.loop_jitter(rec.health.get(n, []), start_ns) for n in ("gait", "servo_bridge")}
    mp, e2e_d = stages["landmarks (MediaPipe)"], stages["end to end → joint targets"]
    interval_ms = 1000.0 / fps
    share = {
        "mediapipe_mean_ms": mp["mean"],
        "of_frame_interval_pct": 100.0 * mp["mean"] / interval_ms,
        "of_end_to_end_pct": 100.0 * mp["mean"] / e2e_d["mean"] if e2e_d["n"] else float("nan"),
    }
    fr = br.frames(rec)
    goals = judge(stages, fr, back, jitter, floor or br.dist([]), interval_ms, one_core)
    return {
        "duration_s": span_s,
        "fps": fps,
        "frame_interval_ms": interval_ms,
        "stages": stages,
        "cpu_pct_of_one_core": cpu,
        "cpu_budget": br.cpu_budget(cpu, fps),
        "frames": fr,
        "backlog": back,
        "queue_depth": br.queue_depths(rec),
        "slowest_frames": br.slowest_frames(lat),
        "engagements": br.engagements(rec),
        "pose_notes": br.pose_notes(rec.poses),
        "loop_jitter": jitter,
        "mediapipe_share": share,
        "goals": goals,
        "undecodable": rec.undecodable,
    }


def _ok(condition: bool) -> bool:
    return bool(condition)


def judge(
    stages: dict[str, dict[str, Any]],
    fr: dict[str, Any],
    back: dict[str, Any],
    jitter: dict[str, dict[str, float]],
    floor: dict[str, float],
    interval_ms: float,
    one_core: bool,
) -> list[dict[str, Any]]:
    """The goals with PASS/FAIL: frames lost, end to end against MediaPipe and the floor, what
    the rest adds against the floor, the gait's lateness; and with ``one_core`` the bound."""
    e2e_p99 = stages["end to end → joint targets"]["p99"]
    mp_p99, over_p99 = stages["landmarks (MediaPipe)"]["p99"], stages["all but MediaPipe"]["p99"]
    floor_p99 = floor["p99"] if floor["n"] else float("nan")
    e2e_bound = min(mp_p99 + br.GOAL_E2E_FLOORS * floor_p99, br.GOAL_E2E_P99_MS)
    gait = jitter["gait"]
    goals = [
        {
            "goal": f"≤ {br.GOAL_LOST_PCT:g} % of captures lost (dropped or skipped at source), "
            "no backlog",
            "measured": f"{fr['lost_pct']:.1f} % ({fr['dropped']} dropped, "
            f"{fr['skipped_at_source']} skipped at source), rise over run "
            f"{back['rise_over_run_ms']:+.1f} ms",
            "pass": _ok(fr["lost_pct"] <= br.GOAL_LOST_PCT) and not back["growing"],
        },
        {
            "goal": f"end-to-end p99 ≤ MediaPipe p99 + {br.GOAL_E2E_FLOORS:g} × floor p99, and "
            f"≤ {br.GOAL_E2E_P99_MS:.0f} ms",
            "measured": f"p99 {e2e_p99:.1f} ms against {e2e_bound:.1f} ms "
            f"({mp_p99:.1f} + {br.GOAL_E2E_FLOORS:g} × {floor_p99:.1f})",
            "pass": _ok(e2e_p99 <= e2e_bound),
        },
        {
            "goal": f"all but MediaPipe ≤ {br.GOAL_OVERHEAD_FLOORS:g} × the transport floor at p99",
            "measured": f"p99 {over_p99:.1f} ms against {br.GOAL_OVERHEAD_FLOORS * floor_p99:.1f} "
            f"ms ({over_p99 / floor_p99:.1f}× the floor)",
            "pass": _ok(over_p99 <= br.GOAL_OVERHEAD_FLOORS * floor_p99),
        },
        {
            "goal": f"gait loop lateness p99 ≤ {br.GOAL_GAIT_JITTER_P99_MS:.0f} ms at 100 Hz",
            "measured": f"p99 {gait['late_p99_ms']:.2f} ms at {gait['tick_hz']:.1f} Hz",
            "pass": _ok(gait["late_p99_ms"] <= br.GOAL_GAIT_JITTER_P99_MS),
        },
    ]
    if one_core:  # the operator side shares one CPU: bounded, if not fast
        goals.append(
            {
                "goal": "one core for the operator side: end-to-end p99 ≤ 3 frame intervals, "
                "no backlog",
                "measured": f"p99 {e2e_p99:.1f} ms ({e2e_p99 / interval_ms:.1f} intervals)",
                "pass": _ok(e2e_p99 <= 3 * interval_ms) and not back["growing"],
            }
        )
    return goals


def run_bench(
    duration_s: float,
    fps: float,
    warmup_s: float = 5.0,
    log_path: Path | None = None,
    floor_s: float = 20.0,
    console: bool = False,
    one_core: bool = False,
    alone_frames: int = 150,
    frames_csv: Path | None = None,
) -> dict[str, Any]:
    """Start router + pipeline, record for ``duration_s`` after warm-up, stop, summarise; then
    measure the transport floor (``bench_floor``) for ``floor_s`` seconds on the same router.
    ``console``: the console too, open in headless Chromium for the whole run. ``one_core``:
    the operator side pinned to one CPU (``pinning``). ``alone_frames``: that many camera
    frames are saved before the pipeline starts, and the landmarker alone is timed on them
    before and after it (``hyperpalm_gesture.cost``; 0 skips it). ``frames_csv``: every frame's
    stage latencies are written there too (``bench_report.write_frames_csv``)."""
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    prefix = pinning(one_core)
    console_port = free_port()
    env = {
        "HYPERPALM_ZENOH_CONNECT": json.dumps([endpoint]),
        "HYPERPALM_CAMERA_DRIVER": "demo",
        "HYPERPALM_CAMERA_FPS": str(fps),
        "HYPERPALM_SERVO_BRIDGE_DRIVER": os.environ.get("HYPERPALM_SERVO_BRIDGE_DRIVER", "sim"),
        "HYPERPALM_CONSOLE_PORT": str(console_port),
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    }
    extra_services = ("robot_camera", "console") if console else ()
    known = by_name()
    names = PIPELINE + tuple(n for n in extra_services if n in known and installed(known[n]))
    if console and "console" not in names:
        raise RuntimeError("bench --console needs the console service installed")
    log_path = log_path or Path(tempfile.gettempdir()) / f"hyperpalm-bench-{port}.log"
    page_out = log_path.with_suffix(".page.json")
    page_out.unlink(missing_ok=True)
    log = open(log_path, "w")  # noqa: SIM115 - the launcher's pump threads write until stop()
    launcher = Launcher(env, out=log)
    collector: Collector | None = None
    affinity = os.sched_getaffinity(0)
    page: dict[str, Any] = {}
    floor: list[float] = []
    hops: list[list[float]] = []
    alone: dict[str, Any] = {}
    try:
        if one_core:
            os.sched_setaffinity(0, {1})  # the listener's threads, made below, inherit it
        router = launcher.start(
            "router",
            [*prefix["operator"], sys.executable, "-m", "hyperpalm_tools", "router", "--listen",
             endpoint],
        )  # fmt: skip
        _wait(  # a loaded machine can take tens of seconds to start Python + zenoh
            lambda: port_open("127.0.0.1", port) or router.poll() is not None,
            90.0,
            "the router did not open its port",
        )
        if router.poll() is not None:
            raise RuntimeError(f"the router exited with {router.returncode} (log: {log_path})")
        collector = Collector(ZenohBus(RuntimeSettings(zenoh_connect=[endpoint])))
        frames_file = log_path.with_suffix(".frames.npz")
        if alone_frames > 0:
            save_frames(launcher, endpoint, frames_file, alone_frames, prefix["operator"])
            alone["before"] = landmarker_alone(launcher, frames_file, prefix["operator"])
        for name in names:
            spec = by_name()[name]
            launcher.start(name, [*prefix[spec.side], sys.executable, "-m", spec.module])
        heard = collector
        _wait(
            lambda: set(READY_TOPICS) <= heard.heard() or bool(launcher.dead()),
            120.0,
            "the pipeline did not produce joint states",
        )
        if launcher.dead():
            raise RuntimeError(f"services exited: {launcher.dead()} (log: {log_path})")
        browser = None
        if console:
            url = f"http://127.0.0.1:{console_port}/"
            _wait(lambda: port_open("127.0.0.1", console_port), 60.0, "no console page")
            browser = launcher.start(
                "browser",
                [*prefix["operator"], sys.executable, "-m", "hyperpalm_tools.bench_browser", url,
                 "--out", str(page_out)],
            )  # fmt: skip
            _wait(
                lambda: page_out.exists() or browser.poll() is not None,
                120.0,
                "the console page did not go live in Chromium",
            )
            if browser.poll() is not None:
                raise RuntimeError(f"the browser exited with {browser.returncode} ({log_path})")
        time.sleep(warmup_s)
        placed = cpus_of({n: launcher.procs[n].pid for n in names if n in launcher.procs})
        load_before, times_before = os.getloadavg(), cpu_times()
        cpu_of = {"router": lambda: proc_cpu_s(router.pid), "bench listener": time.process_time}
        if browser is not None:
            root = browser.pid
            cpu_of["console browser"] = lambda: tree_cpu_s(root)
        cpu0 = {k: f() for k, f in cpu_of.items()}
        start_ns = time.time_ns()
        collector.start()
        time.sleep(duration_s)
        rec = collector.stop()
        stop_ns = time.time_ns()
        cpu1 = {k: f() for k, f in cpu_of.items()}
        load_after, times_after = os.getloadavg(), cpu_times()
        dead = {n: rc for n, rc in launcher.dead().items() if n != "browser"}
        if browser is not None:  # SIGTERM to the script alone: it reads the page, then closes
            browser.terminate()
            with contextlib.suppress(subprocess.TimeoutExpired):
                browser.wait(30.0)
            launcher.terminate(["browser"])
            with contextlib.suppress(OSError, ValueError):
                page = json.loads(page_out.read_text())
        launcher.terminate([n for n in names if n in launcher.procs])
        if alone_frames > 0:
            alone["after"] = landmarker_alone(launcher, frames_file, prefix["operator"])
            frames_file.unlink(missing_ok=True)
        if floor_s > 0:
            floor, hops = measure_floor(launcher, endpoint, fps, floor_s, warmup_s)
    finally:
        if collector is not None:
            collector.close()
        launcher.stop()
        log.close()
        os.sched_setaffinity(0, affinity)
    wall = (stop_ns - start_ns) / 1e9
    extra = {k: 100.0 * (cpu1[k] - cpu0[k]) / wall for k in cpu0}
    floor_d = br.dist(floor)
    report = summarise(rec, start_ns, stop_ns, fps, extra, names, one_core, floor_d)
    if frames_csv is not None:
        br.write_frames_csv(br.frame_latencies(rec), frames_csv)
    report["floor"] = {
        **floor_d,
        "duration_s": floor_s,
        "hops": bench_floor.HOPS,
        # no hops when the floor was not measured (``floor_s`` 0)
        "by_hop": [
            {"hop": n, **br.dist(h)} for n, h in zip(bench_floor.HOP_NAMES, hops, strict=False)
        ],
    }
    report["machine"] = {
        **machine(),
        "loadavg_before": [round(x, 2) for x in load_before],
        "loadavg_after": [round(x, 2) for x in load_after],
        "steal_pct": steal_percent(times_before, times_after),
    }
    report["mode"] = {"console": console, "one_core": one_core}
    report["cpus_by_service"] = placed
    report["landmarker_alone"] = alone
    if console:
        report["console_page"] = page
    report["started_utc"] = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime(start_ns / 1e9))
    report["dead_services"] = dead
    report["log"] = str(log_path)
    return report


def save_frames(
    launcher: Launcher, endpoint: str, path: Path, count: int, prefix: list[str]
) -> None:
    """``count`` consecutive colour frames of the camera service run alone (as configured for
    the run), saved for ``landmarker_alone``; the camera is stopped again."""
    import numpy as np

    from hyperpalm_runtime.zenoh_bus import ZenohBus

    bus = ZenohBus(RuntimeSettings(zenoh_connect=[endpoint]))
    try:
        frames = bus.events(keys.COLOR, maxlen=count, wake=False)
        launcher.start("camera-alone", [*prefix, sys.executable, "-m", "hyperpalm_camera"])
        _wait(lambda: len(frames) > 0, 120.0, "the camera sent no frame")
        time.sleep(1.0)  # past its start-up
        frames.drain()
        _wait(lambda: len(frames) >= count, 60.0 + count / 5.0, "too few camera frames")
        got = frames.drain()[:count]
        launcher.terminate(["camera-alone"])
        launcher.procs.pop("camera-alone", None)  # not a service that died
    finally:
        bus.close()
    images = np.stack([np.asarray(f.image, dtype=np.uint8) for f in got if f.image is not None])
    stamps = np.array([f.header.stamp_ns // 1_000_000 for f in got], dtype=np.int64)
    np.savez(path, images=images, stamps_ms=stamps)


def landmarker_alone(launcher: Launcher, frames: Path, prefix: list[str]) -> dict[str, Any]:
    """The gesture service's landmarker alone on the saved frames (``hyperpalm_gesture.cost``),
    on the operator side's CPUs and at the service's niceness; empty if it failed."""
    out = frames.with_suffix(".alone.json")
    out.unlink(missing_ok=True)
    argv = [*prefix, sys.executable, "-m", "hyperpalm_gesture.cost", str(frames), "--out", str(out)]
    proc = launcher.start("landmarker-alone", argv)
    with contextlib.suppress(subprocess.TimeoutExpired):
        proc.wait(300.0)
    launcher.terminate(["landmarker-alone"])
    launcher.procs.pop("landmarker-alone", None)
    try:
        result: dict[str, Any] = json.loads(out.read_text())
    except (OSError, ValueError):
        return {}
    out.unlink(missing_ok=True)
    return result


def measure_floor(
    launcher: Launcher, endpoint: str, fps: float, duration_s: float, warmup_s: float
) -> tuple[list[float], list[list[float]]]:
    """Capture-to-joint-targets latencies (ms) of the no-work relay chain, run alone, and each
    hop's (``bench_floor.hop_latencies_ms``)."""
    from hyperpalm_runtime.zenoh_bus import ZenohBus

    bus = ZenohBus(RuntimeSettings(robot=bench_floor.ROBOT, zenoh_connect=[endpoint]))
    try:
        chain = [bus.events(t, maxlen=1_000_000, wake=False) for t in bench_floor.CHAIN[1:]]
        targets = chain[-1]
        names = []
        for role in reversed(range(bench_floor.HOPS + 1)):  # the sink end first
            name = f"floor{role}"
            argv = [sys.executable, "-m", "hyperpalm_tools.bench_floor", str(role)]
            launcher.start(name, [*argv, "--fps", str(fps)])
            names.append(name)
        _wait(lambda: len(targets) > 0, 60.0, "the floor chain did not deliver")
        time.sleep(warmup_s)
        for c in chain:
            c.drain()
        time.sleep(duration_s)
        got = [c.drain() for c in chain]
        launcher.terminate(names)
        return bench_floor.floor_latencies_ms(got[-1]), bench_floor.hop_latencies_ms(got)
    finally:
        bus.close()


def _wait(cond: Any, timeout_s: float, what: str) -> None:
    deadline = time.monotonic() + timeout_s
    while not cond():
        if time.monotonic() > deadline:
            raise RuntimeError(what)
        time.sleep(0.1)


def cmd_bench(args: argparse.Namespace) -> int:
    report = run_bench(
        args.duration,
        args.fps,
        args.warmup,
        floor_s=args.floor,
        console=args.console,
        one_core=args.one_core,
        alone_frames=args.alone_frames,
        frames_csv=Path(args.frames) if args.frames else None,
    )
    print(render_text(report))
    if args.json:
        Path(args.json).write_text(json.dumps(json_safe(report), indent=2, default=str) + "\n")
    if args.markdown:
        Path(args.markdown).write_text(render_markdown(report))
    return 0 if not report["dead_services"] else 1


def add_parser(sub: Any) -> None:
    """The ``bench`` subcommand (called from the CLI's build_parser)."""
    p = sub.add_parser("bench", help="time the demo pipeline per stage and end to end")
    p.add_argument("--duration", type=float, default=60.0, help="seconds recorded after warm-up")
    p.add_argument("--fps", type=float, default=30.0, help="demo camera frame rate")
    p.add_argument("--warmup", type=float, default=5.0, help="seconds ignored after start-up")
    p.add_argument(
        "--floor",
        type=float,
        default=20.0,
        help="seconds of the no-work relay chain measured after the pipeline (0: skip)",
    )
    p.add_argument(
        "--console",
        action="store_true",
        help="also run the console, open in headless Chromium for the whole run (as an "
        "operator has it); needs the console's test extra and Debian's chromium",
    )
    p.add_argument(
        "--one-core",
        action="store_true",
        help="pin the operator side (and router, console) to CPU 0 and the robot side to CPU 1",
    )
    p.add_argument(
        "--alone-frames",
        type=int,
        default=150,
        help="camera frames on which the landmarker alone is timed before and after the "
        "pipeline (0: skip)",
    )
    p.add_argument("--json", default=None, metavar="FILE", help="write the report as JSON")
    p.add_argument("--markdown", default=None, metavar="FILE", help="write the tables as Markdown")
    p.add_argument(
        "--frames",
        default=None,
        metavar="FILE",
        help="write every frame's stage latencies as CSV (one row per capture, by capture time)",
    )
    p.set_defaults(func=cmd_bench)
