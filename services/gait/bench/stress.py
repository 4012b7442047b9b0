"""Falls under harsh random commands: a full-envelope command every 2 s, in the MuJoCo sim.

Each seed draws vx ±0.3 m/s, vy ±0.2 m/s, turn ±1 rad/s, roll/pitch/yaw ±0.3 rad and
z ±0.05 m (20 % of draws are stops) and holds each draw for 2 s. The gait runs closed loop on
the sim's body state (as the servo bridge publishes it) and, as the baseline in the same run,
open loop (``balance=False``).

Run: MUJOCO_GL=egl .venv/bin/python services/gait/bench/stress.py [--seeds 8] [--first-seed 1]
    [--seconds 60] [--state-delay 1]
"""

from __future__ import annotations

import argparse
import os
from concurrent.futures import ProcessPoolExecutor

os.environ.setdefault("MUJOCO_GL", "egl")

from hyperpalm_gait.settings import GaitSettings
from hyperpalm_gait.simloop import survive_harsh_commands


def run_seed(seed: int, seconds: float, balance: bool, delay: int) -> tuple[float | None, float]:
    settings = GaitSettings(commander="stress", balance=balance)
    return survive_harsh_commands(seed, seconds, settings, state_delay_ticks=delay)


def _cell(run: tuple[float | None, float]) -> str:
    fell, tilt = run
    return f"{'—' if fell is None else f'{fell:.0f} s'} / {tilt:.1f}°"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument(
        "--state-delay", type=int, default=1, help="extra ticks of body-state age (1: as live)"
    )
    args = ap.parse_args()
    seeds = list(range(args.first_seed, args.first_seed + args.seeds))
    n = len(seeds)
    with ProcessPoolExecutor(args.jobs) as pool:
        runs = {
            balance: list(
                pool.map(run_seed, seeds, [args.seconds] * n, [balance] * n, [args.state_delay] * n)
            )
            for balance in (False, True)
        }
    print("| seed | open loop: fell at / max tilt | balance: fell at / max tilt |")
    print("|---|---|---|")
    for seed, a, b in zip(seeds, runs[False], runs[True], strict=True):
        print(f"| {seed} | {_cell(a)} | {_cell(b)} |")
    for balance, rows in runs.items():
        falls = sum(fell is not None for fell, _ in rows)
        tilts = [tilt for fell, tilt in rows if fell is None]
        worst = f"{max(tilts):.1f}°" if tilts else "–"
        name = "balance" if balance else "open loop"
        print(f"{name}: {falls} of {n} seeds fell; worst tilt without a fall {worst}")


if __name__ == "__main__":
    main()
