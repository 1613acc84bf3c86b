"""A stop that comes while a start is still declaring its subscribers leaves none behind
(server/recorder.py, Recorder._control). The service's --record start runs on its own thread;
a stop from the API in that window once left three subscribers alive, and the next recording
held every state twice (6007 states in a 30 s ride at 100 Hz)."""

from __future__ import annotations

import threading
import time

from server.recorder import Recorder
from twin.bus import Topics


class _Sub:
    def __init__(self, live: set) -> None:
        self.live = live
        live.add(self)

    def undeclare(self) -> None:
        self.live.discard(self)


class _SlowSession:
    """Declaring a subscriber takes 50 ms, as a Zenoh round trip may; no queryable answers."""

    def __init__(self) -> None:
        self.live: set = set()

    def declare_subscriber(self, key, callback):
        time.sleep(0.05)
        return _Sub(self.live)

    def get(self, key, timeout=None):
        return []


def test_a_stop_during_a_start_leaves_exactly_one_recordings_subscribers(tmp_path):
    session = _SlowSession()
    rec = Recorder(lambda: session, Topics("koraidon"), tmp_path)
    first = threading.Thread(target=rec.start)
    first.start()
    time.sleep(0.02)  # the first start is declaring its subscribers
    assert not rec.stop()["recording"]
    first.join()
    assert len(session.live) == 0  # the stop waited for the start, then undeclared all of them
    rec.start()
    assert len(session.live) == 4  # state, events, accepted, course: one recording's
    rec.stop()
    assert len(session.live) == 0 and len(list(tmp_path.glob("*.mcap"))) == 2
