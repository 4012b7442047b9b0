"""The gait's settings as the gait has them, for the command preview: the predicted path must use
the robot's live limits and slews, not the defaults.

Two sources, both from the gait itself over the bus: a get on its ``params/gait`` (at start, and
every ``gait_params_period_s``, which also catches a gait restarted with another config) and each
``params/gait/changed`` it publishes after a live set. The tick takes the newest.
"""

from __future__ import annotations

import json
import logging
import threading

from hyperpalm_robot.gait_tuning import GaitTuning
from hyperpalm_runtime.bus import Bus
from hyperpalm_runtime.params import ParamClient
from hyperpalm_schemas import ParamReply, keys

log = logging.getLogger("hyperpalm.modes")
GAIT = "gait"
"""The gait service's name: its parameter keys are ``params/gait``."""


def tuning_of(reply: ParamReply) -> GaitTuning:
    """The gait's tuning from its parameter reply (values as JSON text)."""
    return GaitTuning.from_values({k: json.loads(v) for k, v in reply.values_json.items()})


class GaitSettingsWatch:
    """Follows the gait's settings; ``take`` gives the tuning when it changed."""

    def __init__(self, bus: Bus) -> None:
        self._client = ParamClient(bus, source="modes")
        self._changed = bus.events(keys.PARAMS_CHANGED, maxlen=16, wake=False)
        self._lock = threading.Lock()
        self._asked: ParamReply | None = None
        self._newest_ns = 0
        self.tuning = GaitTuning()
        self.heard = False
        """Whether the gait has answered (until then: the gait's defaults)."""

    def ask_once(self, timeout_s: float = 1.0) -> bool:
        """Ask the gait for every setting (blocks: a thread's or a test's); True if answered."""
        reply = self._client.get(GAIT, timeout_s=timeout_s)
        if reply is None or not reply.ok or reply.service != GAIT:
            return False
        with self._lock:
            self._asked = reply
        return True

    def take(self) -> GaitTuning | None:
        """The gait's tuning if it differs from the one in use (the newest of the answers and
        change notices since the last call), else None."""
        with self._lock:
            asked, self._asked = self._asked, None
        replies = [r for r in self._changed.drain() if r.service == GAIT and r.ok]
        if asked is not None:
            replies.append(asked)
        newest = max(replies, key=lambda r: r.header.stamp_ns, default=None)
        if newest is None or newest.header.stamp_ns < self._newest_ns:
            return None
        self._newest_ns = newest.header.stamp_ns
        try:
            tuning = tuning_of(newest)
        except (ValueError, TypeError) as exc:  # a value the gait's own model accepted cannot be
            log.warning("gait settings not understood: %s", exc)  # but a different gait's may
            return None
        self.heard = True
        if tuning == self.tuning:
            return None
        self.tuning = tuning
        return tuning
