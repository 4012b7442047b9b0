"""The transport floor for ``hyperpalm bench``: the pipeline's four hops with no work in them.

A source publishes 640x480 colour frames at the camera's rate, and four relays pass each
frame on as the next message of the pipeline (colour → landmarks → hand pose → body command →
joint targets), each a separate process on the same runtime (ZenohBus, ServiceRunner, codec,
SCHED_FIFO) as the real services. What it takes a frame to become joint targets here is what
any pipeline of this shape pays before doing any work; the bench reports its own numbers
against it. The relays use the robot id ``floor``, so they never mix with the pipeline's keys.

``python -m hyperpalm_tools.bench_floor <role>``: role 0 is the source, 1-4 the relays.
"""

from __future__ import annotations

import argparse
import os
import time
from typing import Any

import numpy as np

from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.service import Service, run_service
from hyperpalm_runtime.settings import RuntimeSettings
from hyperpalm_schemas import ColorFrame, JointTargets, Message, keys
from hyperpalm_schemas.keys import Topic
from hyperpalm_schemas.samples import examples
from hyperpalm_tools.bench_collect import Seen
from hyperpalm_tools.bench_report import first_by_origin

ROBOT = "floor"
CHAIN: tuple[Topic[Any], ...] = (
    keys.COLOR,
    keys.LANDMARKS,
    keys.HAND_POSE,
    keys.BODY_COMMAND,
    keys.JOINT_TARGETS,
)
HOPS = len(CHAIN) - 1
HOP_NAMES = (
    "colour → landmarks",
    "landmarks → hand pose",
    "hand pose → body command",
    "body command → joint targets",
)
PRIORITY = 10
"""SCHED_FIFO for every floor process: on a machine left to the floor, one level is enough."""


def _prototype(topic: Topic[Any]) -> Message:
    return next(m for m in examples() if type(m) is topic.message)


class Source(Service):
    """Colour frames the size of the camera's, stamped at capture."""

    name = "floor-source"

    def __init__(self, bus: Bus) -> None:
        super().__init__(bus)
        self.image = np.zeros((480, 640, 3), dtype=np.uint8)

    def tick(self, now_ns: int) -> None:
        stamp = time.time_ns()
        header = self.header(stamp).model_copy(update={"stamp_ns": stamp})
        self.image[0, 0, 0] = header.seq % 256  # a different frame every time
        frame = ColorFrame(
            header=header,
            camera="floor",
            encoding="bgr8",
            width=640,
            height=480,
            image=self.image,
        )
        self.bus.publish(keys.COLOR, frame)


class Relay(Service):
    """Hop ``n``: the newest message of CHAIN[n - 1] in, a CHAIN[n] message out, same origin."""

    rate_hz = None

    def __init__(self, bus: Bus, n: int) -> None:
        super().__init__(bus)
        self.inbox = bus.latest(CHAIN[n - 1])
        self.topic = CHAIN[n]
        self.prototype = _prototype(self.topic)

    def tick(self, now_ns: int) -> None:
        msg = self.inbox.take()
        if msg is None:
            return
        out = self.prototype.model_copy(update={"header": self.header(msg.header.origin_stamp_ns)})
        self.bus.publish(self.topic, out)


def relay(n: int) -> type[Relay]:
    """The class of relay ``n`` (each service needs its own name)."""
    return type(f"Relay{n}", (Relay,), {"name": f"floor-relay{n}"})


def first_stamps(messages: list[Message] | list[JointTargets]) -> dict[int, int]:
    """Origin stamp -> publish stamp of the first message carrying it (frame-less ones skipped)."""
    seen = [Seen(0, m.header.stamp_ns, m.header.origin_stamp_ns, m.header.seq) for m in messages]
    return {o: s.stamp_ns for o, s in first_by_origin(seen).items()}


def floor_latencies_ms(targets: list[JointTargets]) -> list[float]:
    """Capture to joint targets, per frame (the first joint targets carrying each origin)."""
    return [(stamp - origin) / 1e6 for origin, stamp in first_stamps(targets).items()]


def hop_latencies_ms(messages: list[list[Message]]) -> list[list[float]]:
    """Each hop's latency (ms) per frame that reached the chain's end: ``messages[i]`` are
    those of ``CHAIN[i + 1]``, each hop from the previous message's stamp (the first from the
    capture) to the first message of the next carrying the same origin."""
    stamps = [first_stamps(msgs) for msgs in messages]
    origins = sorted(set.intersection(*(set(s) for s in stamps))) if stamps else []
    hops: list[list[float]] = []
    for i, at in enumerate(stamps):
        before = stamps[i - 1] if i else {o: o for o in origins}
        hops.append([(at[o] - before[o]) / 1e6 for o in origins])
    return hops


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("role", type=int, choices=range(HOPS + 1))
    parser.add_argument("--fps", type=float, default=30.0)
    args = parser.parse_args(argv)
    os.environ["HYPERPALM_ROBOT"] = ROBOT
    settings = RuntimeSettings()
    if args.role == 0:
        Source.rate_hz = args.fps  # the camera's rate, one process per role
        run_service(Source, settings, PRIORITY)
    else:
        run_service(lambda bus: relay(args.role)(bus, args.role), settings, PRIORITY)


if __name__ == "__main__":
    main()
