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
"""

from __future__ import annotations

from collections import deque

import numpy as np

SENT_KEPT = 64  # positions sent and not yet reported back: a client lags by a few frames at most
SAME_POSITION_M = 1e-4  # a sent position after the round trip through the client's own frame


class FollowCamera:
    def __init__(self, orbit_m: np.ndarray):
        self.orbit_m = np.asarray(orbit_m, dtype=float).copy()
        self._sent: deque[np.ndarray] = deque(maxlen=SENT_KEPT)
        self._shown = False  # whether the client has reported a position sent here

    def position(self, reported_position: np.ndarray, reported_look_at: np.ndarray,
                 look_at: np.ndarray) -> np.ndarray:
        """Where the camera goes to look at `look_at`, given the client's last report."""
        reported_position = np.asarray(reported_position, dtype=float)
        if any(np.allclose(reported_position, p, rtol=0.0, atol=SAME_POSITION_M) for p in self._sent):
            self._shown = True
        elif self._shown:
            self.orbit_m = reported_position - np.asarray(reported_look_at, dtype=float)  # the user moved it
        return self.place(look_at)

    def place(self, look_at: np.ndarray) -> np.ndarray:
        """Where the camera goes to look at `look_at` on the orbit it has (a tab that connects)."""
        position = np.asarray(look_at, dtype=float) + self.orbit_m
        self._sent.append(position)
        return position
