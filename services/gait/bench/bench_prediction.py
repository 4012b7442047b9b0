"""The command preview's body path against the MuJoCo sim under the gait service: for each
command, held 1.5 s from a standing start, the worst gap between predicted and measured body.

    MUJOCO_GL=egl .venv/bin/python services/gait/bench/bench_prediction.py
"""

from __future__ import annotations

from hyperpalm_gait.prediction_check import COMMANDS, compare


def main() -> None:
    head = ("command (1.5 s)", "position gap mm", "angle gap deg", "travel mm")
    print(f"{head[0]:32s} {head[1]:>16s} {head[2]:>14s} {head[3]:>10s}")
    rows = [compare(name, fields) for name, fields in COMMANDS]
    for r in rows:
        print(f"{r.name:32s} {r.position_mm:16.1f} {r.angle_deg:14.1f} {r.travel_mm:10.1f}")
    worst_mm, worst_deg = max(r.position_mm for r in rows), max(r.angle_deg for r in rows)
    print(f"{'worst':32s} {worst_mm:16.1f} {worst_deg:14.1f}")


if __name__ == "__main__":
    main()
