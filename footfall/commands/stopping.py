"""A long command stops the same way on Ctrl-C, a kill and a batch scheduler's SIGTERM: as
KeyboardInterrupt, which saves and exits 130. SIGINT is set too, since a background job
(nohup ... &) starts with it ignored."""

from __future__ import annotations

import signal


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def stop_like_ctrl_c() -> None:
    signal.signal(signal.SIGTERM, _interrupt)
    signal.signal(signal.SIGINT, _interrupt)
