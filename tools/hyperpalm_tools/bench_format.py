"""Text and Markdown tables of a ``hyperpalm bench`` report."""

from __future__ import annotations

import math
from typing import Any


def _f(value: Any, digits: int = 1) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    return f"{value:.{digits}f}"


def stage_rows(report: dict[str, Any]) -> list[list[str]]:
    interval = report["frame_interval_ms"]
    rows = []
    for name, d in report["stages"].items():
        share = 100.0 * d["p99"] / interval if d["n"] else float("nan")
        rows.append(
            [name, str(d["n"]), _f(d["p50"]), _f(d["p95"]), _f(d["p99"]), _f(share, 0) + " %"]
        )
    return rows


STAGE_HEAD = ["stage", "frames", "p50 ms", "p95 ms", "p99 ms", "p99 / frame interval"]


def _table(head: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _plain(head: list[str], rows: list[list[str]]) -> list[str]:
    widths = [max(len(x) for x in col) for col in zip(head, *rows, strict=False)]
    fmt = "  ".join(f"{{:<{w}}}" if i == 0 else f"{{:>{w}}}" for i, w in enumerate(widths))
    return [fmt.format(*head)] + [fmt.format(*r) for r in rows]


def _details(report: dict[str, Any]) -> list[tuple[str, str]]:
    fr, back, share = report["frames"], report["backlog"], report["mediapipe_share"]
    cpu = ", ".join(f"{k} {_f(v, 0)} %" for k, v in report["cpu_pct_of_one_core"].items())
    jit = report["loop_jitter"]
    return [
        *_floor(report),
        ("CPU (% of one core)", cpu),
        *_placement(report),
        *_budget(report),
        (
            "frames",
            f"{fr['camera']} sent, {fr['landmarks']} with landmarks, {fr['dropped']} dropped "
            f"({_f(fr['dropped_pct'])} %); {fr.get('skipped_at_source', 0)} more skipped at the "
            f"source while the landmarker was busy; lost {_f(fr.get('lost_pct'))} % of "
            "captures; gesture Latest overwrites "
            f"{fr['gesture_latest_overwrites']}, camera grab overwrites "
            f"{fr['camera_grab_overwrites']}",
        ),
        (
            "backlog",
            f"{back.get('chain', 'latency')}: slope {_f(back['slope_ms_per_min'], 2)} ms/min, "
            "rise over run "
            f"{_f(back['rise_over_run_ms'])} ms, halves' p50 {_f(back['first_half_p50_ms'])} → "
            f"{_f(back['second_half_p50_ms'])} ms: {'GROWING' if back['growing'] else 'steady'}",
        ),
        *_queues(report),
        *_slowest(report),
        *_engagements(report),
        *_pose_notes(report),
        (
            "MediaPipe",
            f"mean {_f(share['mediapipe_mean_ms'])} ms = {_f(share['of_frame_interval_pct'], 0)} % "
            f"of the {_f(report['frame_interval_ms'])} ms frame interval, "
            f"{_f(share['of_end_to_end_pct'], 0)} % of the mean end-to-end latency",
        ),
        *[
            (
                f"{name} loop",
                f"{_f(j['tick_hz'])} Hz, lateness p50 {_f(j['late_p50_ms'], 2)} ms, "
                f"p99 {_f(j['late_p99_ms'], 2)} ms; tick duration p99 {_f(j['tick_p99_ms'], 2)} ms",
            )
            for name, j in jit.items()
        ],
        *_alone(report),
        *_mode(report),
    ]


def _alone(report: dict[str, Any]) -> list[tuple[str, str]]:
    """The landmarker alone on the run's frames, before and after, against its in-run time."""
    alone = report.get("landmarker_alone") or {}
    mp = report["stages"]["landmarks (MediaPipe)"]
    rows = []
    for when in ("before", "after"):
        a = alone.get(when) or {}
        wall, cpu = a.get("wall_ms") or {}, a.get("process_cpu_ms") or {}
        if not wall.get("n"):
            continue

        def ratio(q: str, wall: dict[str, Any] = wall) -> str:
            return _f(mp[q] / wall[q] if wall[q] > 0 and mp["n"] else float("nan"), 2)

        rows.append(
            (
                f"landmarker alone, {when} the pipeline",
                f"{wall['n']} frames: p50 {_f(wall['p50'])}, p99 {_f(wall['p99'])} ms "
                f"(process CPU p50 {_f(cpu.get('p50'))} ms; {a.get('threads')} threads, "
                f"niceness {a.get('niceness')}); in the pipeline {ratio('p50')}× at p50, "
                f"{ratio('p99')}× at p99",
            )
        )
    return rows


def _queues(report: dict[str, Any]) -> list[tuple[str, str]]:
    """Queue depth per hop: newer frames already on a hop's input when it published."""
    depths = report.get("queue_depth") or {}
    return [
        (
            f"queue {name}",
            f"newer inputs waiting p50 {_f(q['p50'], 0)}, p99 {_f(q['p99'], 0)}, "
            f"max {_f(q['max'], 0)}; halves' means {_f(q['first_half_mean'], 2)} → "
            f"{_f(q['second_half_mean'], 2)} ({q['n']} outputs)",
        )
        for name, q in depths.items()
        if q["n"]
    ]


def _mode(report: dict[str, Any]) -> list[tuple[str, str]]:
    """How the run was set up (console open, one core), if not the plain pipeline."""
    mode, rows = report.get("mode") or {}, []
    if mode.get("one_core"):
        rows.append(("pinning", "operator side, router, console on CPU 0; robot side on CPU 1"))
    if mode.get("console"):
        page = report.get("console_page") or {}
        shown = page.get("fps_shown")
        rows.append(
            (
                "console page",
                f"open in headless Chromium; shown {shown['hand']:g} hand and "
                f"{shown['robot']:g} robot frames/s"
                if shown
                else "open in headless Chromium; no frame count (the page did not report)",
            )
        )
    return rows


def _slowest(report: dict[str, Any]) -> list[tuple[str, str]]:
    """Where "all but MediaPipe" went in the slowest frames, beside the median ones."""
    sf = report.get("slowest_frames")
    if not sf:
        return []

    def line(s: dict[str, Any]) -> str:
        parts = ", ".join(f"{name} {_f(ms)}" for name, ms in s["parts_ms"].items())
        return (
            f"{_f(s['total_ms'])} ms = {parts} (pose the later input in "
            f"{_f(s['pose_later_pct'], 0)} %, its estimator {_f(s['estimator_ms'])} ms)"
        )

    slow, mid = sf["slowest"], sf["median"]
    return [
        (
            "where the slowest frames went",
            f"all but MediaPipe in its slowest {slow['n']} frames (≥ {_f(slow['from_ms'])} ms): "
            f"{line(slow)}; in the {mid['n']} median frames: {line(mid)}",
        )
    ]


def _engagements(report: dict[str, Any]) -> list[tuple[str, str]]:
    """How the engagements ended (older reports have none)."""
    eng = report.get("engagements")
    if eng is None:
        return []
    stops = "; ".join(
        f"{s['count']} × {s['example']!r} after "
        + ", ".join(f"{t:.1f}" for t in s["drove_s"])
        + " s"
        for s in eng["stops"].values()
    )
    return [("engagements", f"{eng['engaged']} engaged; stops: {stops or 'none'}")]


def _pose_notes(report: dict[str, Any]) -> list[tuple[str, str]]:
    """Why hand poses could not drive (older reports have none)."""
    notes = report.get("pose_notes")
    if notes is None:
        return []
    why = "; ".join(f"{n} × {note!r}" for note, n in notes["by_note"].items())
    text = f"{notes['valid']} valid ({notes['with_depth']} with depth), "
    text += f"{notes['noted']} not to drive"
    if why:
        run_ms = _f(notes["longest_run_ms"])
        text += f": {why}; longest run {notes['longest_run']} frames ({run_ms} ms)"
    return [("hand poses", text)]


def _budget(report: dict[str, Any]) -> list[tuple[str, str]]:
    """Each service's CPU against its budget (older reports have none)."""
    budget = report.get("cpu_budget")
    if not budget or not budget["services"]:
        return []
    each = ", ".join(
        f"{name} {_f(r['pct'], 0)} / {_f(r['budget_pct'], 0)} %"
        for name, r in budget["services"].items()
    )
    over = ", ".join(budget["over"]) or "none"
    return [("CPU budget (used / budget)", f"{each}; over budget: {over}")]


def _placement(report: dict[str, Any]) -> list[tuple[str, str]]:
    """Which CPUs each service ran on, as ranges (``cpu_placement``)."""
    placed = report.get("cpus_by_service")
    if not placed:
        return []
    return [("CPUs by service", ", ".join(f"{n} {_ranges(c)}" for n, c in placed.items()))]


def _ranges(cpus: list[int]) -> str:
    """``[0, 1, 2, 5]`` as ``0-2,5``."""
    runs: list[list[int]] = []
    for c in sorted(cpus):
        if runs and runs[-1][-1] == c - 1:
            runs[-1].append(c)
        else:
            runs.append([c])
    return ",".join(str(r[0]) if len(r) == 1 else f"{r[0]}-{r[-1]}" for r in runs)


def _floor(report: dict[str, Any]) -> list[tuple[str, str]]:
    """The no-work relay chain against the pipeline's own overhead, if it was measured."""
    fl = report.get("floor")
    if not fl or not fl.get("n"):
        return []
    over = report["stages"]["all but MediaPipe"]

    def ratio(q: str) -> str:
        return _f(over[q] / fl[q] if fl[q] > 0 and over["n"] else float("nan"), 1)

    rows = [
        (
            "transport floor",
            f"{fl['hops']} hops with no work (same runtime, colour frame first), alone for "
            f"{_f(fl['duration_s'], 0)} s: p50 {_f(fl['p50'])}, p95 {_f(fl['p95'])}, "
            f"p99 {_f(fl['p99'])} ms over {fl['n']} frames; all but MediaPipe is "
            f"{ratio('p50')}× the floor at p50, {ratio('p99')}× at p99",
        )
    ]
    if fl.get("by_hop"):
        hops = "; ".join(f"{h['hop']} {_f(h['p50'])} / {_f(h['p99'])}" for h in fl["by_hop"])
        rows.append(("floor by hop", f"{hops} ms (p50 / p99)"))
    return rows


def _goal_lines(report: dict[str, Any]) -> list[str]:
    return [
        f"{'PASS' if g['pass'] else 'FAIL'}  {g['goal']}: {g['measured']}" for g in report["goals"]
    ]


def _machine_line(report: dict[str, Any]) -> str:
    m = report["machine"]
    kernel = f", kernel preemption {m['preemption']}" if m.get("preemption") else ""
    return (
        f"{m['nproc']} cores, {m['cpu_model']}, Python {m['python']}{kernel}; load average "
        f"{' / '.join(_f(x, 2) for x in m['loadavg_before'])} before, "
        f"{' / '.join(_f(x, 2) for x in m['loadavg_after'])} after (1/5/15 min)"
        + (f"; CPU stolen by the hypervisor {_f(m['steal_pct'])} %" if "steal_pct" in m else "")
    )


def render_text(report: dict[str, Any]) -> str:
    lines = [
        f"hyperpalm bench: {_f(report['duration_s'], 0)} s at {report['fps']:g} fps, "
        f"started {report['started_utc']} UTC",
        _machine_line(report),
        "",
        *_plain(STAGE_HEAD, stage_rows(report)),
        "",
        *[f"{k}: {v}" for k, v in _details(report)],
        "",
        *_goal_lines(report),
    ]
    if report.get("dead_services"):
        lines.append(f"services that died: {report['dead_services']} (log {report['log']})")
    return "\n".join(lines)


def render_markdown(report: dict[str, Any]) -> str:
    lines = [
        f"Measured {report['started_utc']} UTC, {_f(report['duration_s'], 0)} s at "
        f"{report['fps']:g} fps: {_machine_line(report)}.",
        "",
        *_table(STAGE_HEAD, stage_rows(report)),
        "",
        *_table(["", ""], [[k, v] for k, v in _details(report)]),
        "",
        *[f"- **{line[:4]}**{line[4:]}" for line in _goal_lines(report)],
    ]
    return "\n".join(lines) + "\n"


def json_safe(value: Any) -> Any:
    """NaN and inf become None, so the JSON file is valid JSON."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {str(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    return value
