"""The preview gate: each engagement's command is held back until the operator confirms it
(pure, time passed in).

With ``preview`` on when an Open engages, the robot holds (zero velocity, pose held) while the
hand sets the would-be command, shown as a ghost. A confirm naming this engagement (the console's
button, from the operator only) or the hand held still for ``preview_still_s`` on a command
that moves the robot releases it; the live command then flows until the engagement ends (a
Close, a timeout, the interlock). The next engagement previews again. The setting is read at
each engagement, so switching it while driving changes the next one, never the one in hand.
"""

from __future__ import annotations

import numpy as np

from hyperpalm_modes.mapping import Motion
from hyperpalm_modes.settings import ModesSettings
from hyperpalm_schemas import HandPose, PreviewConfirm
from hyperpalm_schemas.rotations import geodesic_deg, quat_to_matrix

_MOVES = 1e-3
"""A would-be command this far (m/s, rad/s, m or rad) from the held one moves the robot."""


class PreviewGate:
    """Whether the engagement in hand is held back, and what releases it."""

    def __init__(self, s: ModesSettings) -> None:
        self.s = s
        self.engagement = 0
        """Counts engagements; a confirm must name the current one."""
        self.previewing = False
        """This engagement started with preview on (it is held until confirmed)."""
        self.confirmed = False
        self.how = ""
        """What released the engagement: 'button' or 'still' ('' while held or without preview)."""
        self._anchor: HandPose | None = None
        self._still_from_ns = 0
        self.still_s = 0.0

    @property
    def holding(self) -> bool:
        return self.previewing and not self.confirmed

    def engage(self, now_ns: int) -> None:
        self.engagement += 1
        self.previewing, self.confirmed, self.how = self.s.preview, False, ""
        self._anchor, self.still_s = None, 0.0
        self._still_from_ns = now_ns

    def stop(self) -> None:
        """The engagement ended: nothing is held until the next one."""
        self.previewing, self.confirmed = False, False
        self._anchor, self.still_s = None, 0.0

    def confirm(self, msg: PreviewConfirm) -> str:
        """A confirm from the bus; '' if it released the engagement, else why not."""
        if not msg.confirm:
            return "confirm is not true"
        if not self.holding:
            return "nothing is held"
        if msg.engagement != self.engagement:
            return f"names engagement {msg.engagement}, not the one held ({self.engagement})"
        self.confirmed, self.how = True, "button"
        return ""

    def hand(self, pose: HandPose | None, would: Motion, held: Motion, now_ns: int) -> None:
        """The drive pose on a held tick: a hand that stays within ``preview_still_m`` and
        ``preview_still_rad`` of where it came to rest for ``preview_still_s`` (a mean speed
        under about 3 cm/s), on a command that moves the robot, confirms."""
        if not self.holding:
            return
        moves = any(
            abs(a - b) > _MOVES
            for a, b in zip(would.as_fields().values(), held.as_fields().values(), strict=True)
        )
        if pose is None or not moves:
            self._anchor, self.still_s = None, 0.0
            return
        a = self._anchor
        if a is None or not self._near(a, pose):
            self._anchor, self._still_from_ns = pose, now_ns
        self.still_s = (now_ns - self._still_from_ns) / 1e9
        if self.still_s >= self.s.preview_still_s:
            self.confirmed, self.how = True, "still"

    def _near(self, a: HandPose, b: HandPose) -> bool:
        moved = float(np.linalg.norm(np.subtract(a.position_m, b.position_m)))
        turned = np.radians(
            geodesic_deg(quat_to_matrix(a.quaternion_wxyz), quat_to_matrix(b.quaternion_wxyz))
        )
        return moved <= self.s.preview_still_m and turned <= self.s.preview_still_rad
