"""A browser camera that follows the robot and keeps the user's orbit (camera minus target).

The orbit cannot be read back each frame as the client's reported position minus its target.
Viser sets a camera's position and its target in two messages, and a client reports its camera
whenever it moves, so a report can pair the new position with the old target or the old position
with the new one: an orbit read from it is off by the robot's motion over a frame, and those errors
add up over a walk (20 cm over a 0.8 m walk, measured; enough to lose the robot's footprints off
the bottom of the view). So the orbit changes only where a client reports a position this camera
did not send: the user's own orbit, zoom or pan.

Nor is a report from before the client has shown a position this camera sent: a tab that is still
loading reports the browser's default view (3 m out on each axis) or the server's initial one, and
an orbit taken from the default keeps the robot a speck 5 m away for good.

And the camera moves again only once the client has shown its last move (or after RESEND_S): a
browser that renders in software on busy cores draws a frame every few seconds, and moves sent at
the draw rate would pile up there while its reports, seconds old, fall out of what is remembered as
sent and read as the user's (seen: reports 64 frames old, each turning the orbit by the walk since).
"""

from __future__ import annotations

import time
from collections import deque
from typing import Callable

import numpy as np

SENT_KEPT = 16  # positions sent and maybe not yet reported back: one a RESEND_S at most while one lags
SAME_POSITION_M = 1e-4  # a sent position after the round trip through the client's own frame
RESEND_S = 1.0  # a move the client has not shown by then is sent again, from where the robot is now


class FollowCamera:
    def __init__(self, orbit_m: np.ndarray, clock: Callable[[], float] = time.monotonic):
        self.orbit_m = np.asarray(orbit_m, dtype=float).copy()
        self._sent: deque[np.ndarray] = deque(maxlen=SENT_KEPT)
        self._shown = False  # whether the client has reported a position sent here
        self._clock = clock
        self._sent_at_s = -np.inf  # when the last move was sent

    def position(self, reported_position: np.ndarray, reported_look_at: np.ndarray,
                 look_at: np.ndarray) -> np.ndarray | None:
        """Where the camera goes to look at `look_at`, given the client's last report; None while the
        client has not yet shown the last move (the camera is left as it is)."""
        reported_position = np.asarray(reported_position, dtype=float)
        sent = [np.allclose(reported_position, p, rtol=0.0, atol=SAME_POSITION_M) for p in self._sent]
        waiting = self._clock() - self._sent_at_s < RESEND_S  # the last move sent may yet show (none: -inf)
        if any(sent):
            self._shown = True
            if not sent[-1] and waiting:
                return None  # an earlier move: the last one is still on its way
        elif self._shown:
            self.orbit_m = reported_position - np.asarray(reported_look_at, dtype=float)  # the user moved it
        elif waiting:
            return None  # still loading: its own camera, until the placement arrives
        return self.place(look_at)

    def place(self, look_at: np.ndarray) -> np.ndarray:
        """Where the camera goes to look at `look_at` on the orbit it has (a tab that connects)."""
        position = np.asarray(look_at, dtype=float) + self.orbit_m
        self._sent.append(position)
        self._sent_at_s = self._clock()
        return position
