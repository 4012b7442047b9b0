"""Run every fault scenario once and print the table (markdown) for docs/faults.md / README.

    python tests/faults/fault_table.py [--only robot|pipeline] [--write docs/faults.md]

``--write`` replaces the text between the ``<!-- fault-table -->`` markers in that file.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

import scenarios as sc
from conftest import PIPELINE_ENV, ROBOT_ENV
from rig import Commander, rig

START, END = "<!-- fault-table -->", "<!-- /fault-table -->"
HEAD = ["fault", "expected behaviour", "time to safe", "recovery", "also measured"]


def robot_rows(log: Path) -> list[sc.Row]:
    with rig(("gait", "servo_bridge"), ROBOT_ENV, log) as r:
        c = Commander(r.operator_bus)
        c.running.set()
        try:
            return [
                sc.kill_service(r, "gait", down_s=4.0),
                sc.freeze_service(r, "gait"),
                sc.kill_bridge(r),
                sc.link_fault(r, c, "operator link cut 2 s", r.proxy.cut, r.proxy.restore),
                sc.link_fault(r, c, "operator link blackholed 2 s", r.proxy.pause, r.proxy.resume),
                sc.slow_link(r, c, 0.3),
                sc.link_fault(
                    r,
                    c,
                    "operator router killed 1.5 s, restarted",
                    lambda: r.kill("router_operator"),
                    lambda: r.restart("router_operator"),
                    down_s=1.5,
                ),
                sc.restart_robot_router(r),
            ]
        finally:
            c.close()


def pipeline_rows(log: Path) -> list[sc.Row]:
    services = ("camera", "gesture", "pose", "modes", "gait", "servo_bridge")
    stops = "modes stops (input lost 250 ms), gait stands"
    with rig(services, PIPELINE_ENV, log) as r:
        rows = []
        for name in ("camera", "gesture", "pose", "modes"):
            rows.append(
                sc.pipeline_fault(
                    r,
                    f"kill {name} (SIGKILL), restart",
                    sc.GAIT if name == "modes" else stops,
                    lambda n=name: r.kill(n),
                    lambda n=name: r.restart(n),
                )
            )
        for name, expected in (("camera", stops), ("modes", sc.GAIT)):
            rows.append(
                sc.pipeline_fault(
                    r,
                    f"{name} frozen (SIGSTOP 2 s, SIGCONT)",
                    expected,
                    lambda n=name: r.kill(n, signal.SIGSTOP),
                    lambda n=name: r.kill(n, signal.SIGCONT),
                )
            )
        return rows


def markdown(rows: list[sc.Row]) -> str:
    lines = ["| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    lines += ["| " + " | ".join(row.cells()) + " |" for row in rows]
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--only", choices=["robot", "pipeline"], default=None)
    p.add_argument("--write", type=Path, default=None)
    args = p.parse_args()
    log = Path(tempfile.mkdtemp(prefix="hp-faults-")) / "services.log"
    rows: list[sc.Row] = []
    if args.only in (None, "robot"):
        rows += robot_rows(log)
    if args.only in (None, "pipeline"):
        rows += pipeline_rows(log)
    table = markdown(rows)
    print(table)
    print(f"(service logs: {log})", file=sys.stderr)
    if args.write:
        text = args.write.read_text()
        head, rest = text.split(START, 1)
        _, tail = rest.split(END, 1)
        args.write.write_text(f"{head}{START}\n{table}\n{END}{tail}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
