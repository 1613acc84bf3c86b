"""`--foxglove PORT`: the live state on a Foxglove WebSocket (foxglove-sdk), for Foxglove's app.

Channels carry the twin's JSON as published, with the state's JSON Schema, named after the
Zenoh keys (`koraidon/state`, `koraidon/events`), so Foxglove's Plot panel takes
`/koraidon/state.roll_rad` directly. The robot for the 3D panel goes on `/tf` and `/scene`
(server/foxglove_scene.py): a thread of its own asks for the model, sends the scene (again every
few seconds, for a panel opened late) and the bodies' frames at 30 Hz from the latest state, so
Zenoh's callbacks only store. Loopback only: the Foxglove WebSocket protocol has no token, so it
never leaves 127.0.0.1 (from elsewhere: an SSH tunnel), whatever --host the API has.
"""

from __future__ import annotations

import json
import threading

import foxglove
from foxglove import Channel
from foxglove.channels import FrameTransformsChannel, SceneUpdateChannel

from server.foxglove_scene import SCENE_TOPIC, TF_HZ, TF_TOPIC, RobotFoxglove, course_scene, no_course
from twin.bus import Topics
from twin.contract import state_schema

DEFAULT_PORT = 8765
SCENE_EVERY_S = 5.0  # the scene (and the model it comes from) again, for a panel opened late


class FoxgloveLive:
    def __init__(self, topics: Topics, port: int = DEFAULT_PORT, model_fn=None, course_fn=None) -> None:
        """model_fn() -> the `koraidon/model` document or None; course_fn() -> the latest `koraidon/course` or None."""
        self.server = foxglove.start_server(name="koraidon twin", host="127.0.0.1", port=port)
        self.state = Channel(topics.state, schema=state_schema(), message_encoding="json")
        self.events = Channel(topics.events, schema={"type": "object"}, message_encoding="json")
        self.tf = FrameTransformsChannel(TF_TOPIC)
        self.scene = SceneUpdateChannel(SCENE_TOPIC)
        self._model_fn, self._course_fn = model_fn, course_fn
        self._latest: bytes | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self.robot: RobotFoxglove | None = None
        self._thread = threading.Thread(target=self._run, name="foxglove-3d", daemon=True)
        if model_fn is not None:
            self._thread.start()

    @property
    def port(self) -> int:
        return self.server.port

    def on_state(self, raw: bytes) -> None:
        self.state.log(raw)
        with self._lock:
            self._latest = raw

    def on_event(self, raw: bytes) -> None:
        self.events.log(raw)

    def _run(self) -> None:
        model, course, next_scene = None, None, 0.0
        clock, sent = 0.0, None
        while not self._stop.wait(1.0 / TF_HZ):
            clock += 1.0 / TF_HZ
            if clock >= next_scene:
                doc = self._model_fn()
                if doc is not None:
                    if doc != model:
                        model, self.robot = doc, RobotFoxglove(doc)
                    self.scene.log(self.robot.scene())
                    course = None  # the course's entity again too
                next_scene = clock + SCENE_EVERY_S
            with self._lock:
                raw = self._latest
            if self.robot is not None and raw is not None and raw is not sent:  # a frame per new state, never one twice
                sent = raw
                try:
                    self.tf.log(self.robot.transforms(json.loads(raw), every=True))
                except (ValueError, KeyError):
                    pass
            status = self._course_fn() if self._course_fn is not None else None
            name = status.get("course") if status else None
            if name != course:
                from twin.courses import COURSES, load

                course = name
                self.scene.log(course_scene(load(name)) if name in COURSES else no_course())

    def close(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)
        self.server.stop()
