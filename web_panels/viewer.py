"""`python -m web_panels.viewer`: the 3D view in viser, fed by the twin's Zenoh topics only.

Gets the geometry from `<prefix>/model`, poses it from `<prefix>/state` at up to
60 Hz (one `atomic()` block per frame), shows gait phases and balance, and
only watches: pause, resume and reset are the dashboard's (viser has no Origin check or
token, so any page could press a button here; issue 14). It binds to loopback only. It
imports nothing of the simulation, so the same view could face the real robot.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading
import time

import numpy as np
import viser
import zenoh

from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX, BackgroundSession, Topics, encode, zenoh_config
from twin.courses import COURSES
from twin.courses import load as load_course
from web_panels.course_scene import CourseScene
from web_panels.scene import RobotScene, phase_dials_svg
from server.guard import is_loopback
from web_panels.view_guard import guarded_serve

STALE_S = 1.0  # no state for this long: the view says stale
FRAME_HZ = 60.0
DEFAULT_CAMERA_OFFSET = np.array([-2.3, -3.0, 1.3])  # behind-left of the robot, m
PANEL_HZ = 10.0


class Viewer:
    def __init__(self, host: str = "127.0.0.1", port: int = 8080, endpoint: str = DEFAULT_ENDPOINT,
                 prefix: str = DEFAULT_PREFIX) -> None:
        if not is_loopback(host):
            # viser serves its page and WebSocket with no token (its own default host is 0.0.0.0).
            raise ValueError(f"refusing to bind the 3D view to {host}: it has no authentication; "
                             "it binds to loopback only (reach it from elsewhere through an SSH tunnel)")
        self.topics = Topics(prefix)
        # viser starts its server on a thread of its own: keep our guard in place until it has bound.
        with guarded_serve(host):
            self.server = viser.ViserServer(host=host, port=port, label="Koraidon twin", verbose=False)
            self.server.get_port()
        self.port = self.server.get_port()  # viser moves silently when the port is taken
        self.url = f"http://{host}:{self.port}/"
        self._lock = threading.Lock()
        self._latest: bytes | None = None
        self._alive = False
        self._model_stale = True
        self.frames = 0
        self.fps = 0.0
        self.scene: RobotScene | None = None
        self._builds = 0
        self._camera_offsets: dict = {}
        self.stop_event = threading.Event()
        self._handles: list = []
        self._course_msg: dict | None = None
        self._seek: dict | None = None  # the moment of the history shown, or None: live
        self.course_scene: CourseScene | None = None
        self._course_builds = 0
        self._bg = BackgroundSession(zenoh_config(connect=[endpoint]), self._declare)
        self._build_gui()
        self.server.scene.set_up_direction("+z")
        self.server.scene.add_light_hemisphere("/light", intensity=1.0)
        self.server.scene.add_light_directional("/sun", intensity=1.4, wxyz=(0.88, 0.28, -0.36, 0.0))

    def _declare(self, session: zenoh.Session) -> None:
        lv = session.liveliness()
        self._handles = [
            session.declare_subscriber(self.topics.state, self._on_state),
            session.declare_subscriber(self.topics.events, self._on_event),
            session.declare_subscriber(self.topics.course, self._on_course),
            session.declare_subscriber(self.topics.view_seek, self._on_seek),
            lv.declare_subscriber(self.topics.alive_twin, self._on_alive, history=True),
            lv.declare_token(self.topics.alive_viewer),
            session.declare_queryable(self.topics.viewer_info, self._on_info),
        ]

    @property
    def session(self) -> zenoh.Session | None:
        return self._bg.session

    # -- Zenoh callbacks (store only) ------------------------------------------------------
    def _on_state(self, sample) -> None:
        with self._lock:
            self._latest = sample.payload.to_bytes()
            self._latest_at = time.monotonic()

    def _on_event(self, sample) -> None:
        try:
            ev = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        if ev.get("type") in ("reset", "started"):
            self._model_stale = True  # the rider may have been switched

    def _on_course(self, sample) -> None:
        try:
            doc = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        if isinstance(doc, dict):
            with self._lock:
                self._course_msg = doc

    def _on_seek(self, sample) -> None:
        """The dashboard's timeline: a moment of the history to show, or live again (server/app.py)."""
        try:
            doc = json.loads(sample.payload.to_bytes())
        except ValueError:
            return
        if isinstance(doc, dict) and doc.get("mode") in ("history", "live"):
            if doc["mode"] == "history" and not isinstance(doc.get("state"), dict):
                return
            with self._lock:
                self._seek = None if doc["mode"] == "live" else doc

    def _show_course(self) -> None:
        """The course of the lap on `koraidon/course` drawn on the ground (web_panels/course_scene.py)."""
        with self._lock:
            doc = self._course_msg
        name = doc.get("course") if doc else None
        if name not in COURSES:
            name = None
        if name != (self.course_scene.course.name if self.course_scene else None):
            with self.server.atomic():
                if self.course_scene is not None:
                    self.course_scene.remove()
                self.course_scene = None
                if name is not None:
                    self._course_builds += 1
                    self.course_scene = CourseScene(self.server, load_course(name), root=f"/course{self._course_builds}")
        if self.course_scene is not None:
            self.course_scene.mark_passed(int(doc.get("gates_passed", 0)))
            lap = doc.get("lap_time_s") if doc.get("finished") else doc.get("lap_t_s", 0.0)
            done = " · **finished**" if doc.get("finished") else ""
            self.course_panel.content = (f"**{self.course_scene.course.title}** · lap {lap:.1f} s · gates "
                                         f"{doc.get('gates_passed', 0)}/{doc.get('gates_total', 0)} · cones {doc.get('cones_touched', 0)}{done}")
        else:
            self.course_panel.content = "No course: pick one in the dashboard."

    def _on_alive(self, sample) -> None:
        alive = sample.kind == zenoh.SampleKind.PUT
        self._alive = alive
        if alive:
            self._model_stale = True

    def _on_info(self, query) -> None:
        query.reply(self.topics.viewer_info, encode({
            "url": self.url, "fps": self.fps, "scene_builds": self._builds, "clients": len(self.server.get_clients()),
        }))

    # -- GUI -------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_layout="floating", dark_mode=False)
        self.banner = gui.add_markdown("**Connecting to the twin...**")
        with gui.add_folder("Gait and balance"):
            self.status = gui.add_markdown("")
            self.roll_bar = gui.add_progress_bar(0.0, color="green")
            self.dials = gui.add_html("")
        with gui.add_folder("Course"):
            self.course_panel = gui.add_markdown("No course: pick one in the dashboard.")
        with gui.add_folder("View and simulation"):
            self.follow = gui.add_checkbox("Follow the robot", initial_value=True, hint="Untick to orbit and zoom freely")
            reset_view = gui.add_button("Reset view")
            gui.add_markdown("Pause, resume and reset: in the dashboard.")
        self._paused = False

        @reset_view.on_click
        def _(event) -> None:
            self._reset_camera(event.client)

        @self.server.on_client_connect
        def _(client) -> None:
            self._reset_camera(client)

    def _robot_xy(self) -> np.ndarray:
        with self._lock:
            raw = self._latest
        if raw is None:
            return np.zeros(3)
        p = json.loads(raw)["base"]["pos_m"]
        return np.array([p[0], p[1], 0.8])

    def _reset_camera(self, client) -> None:
        self._place_camera(client, self._robot_xy(), DEFAULT_CAMERA_OFFSET)

    def _place_camera(self, client, target: np.ndarray, offset: np.ndarray) -> None:
        with client.atomic():
            client.camera.up_direction = (0.0, 0.0, 1.0)
            client.camera.look_at = tuple(target)
            client.camera.position = tuple(target + offset)
        self._camera_offsets[client.client_id] = np.array(offset, dtype=float)

    def _follow(self, target: np.ndarray) -> None:
        """Keep each client's camera at its offset from the robot (untick Follow to orbit freely)."""
        for client in self.server.get_clients().values():
            self._place_camera(client, target, self._camera_offsets.get(client.client_id, DEFAULT_CAMERA_OFFSET))

    # -- model -----------------------------------------------------------------------------
    def _fetch_model(self) -> dict | None:
        if self.session is None:
            return None
        try:
            for reply in self.session.get(self.topics.model, timeout=2.0):
                if reply.ok is not None:
                    return json.loads(reply.ok.payload.to_bytes())
        except Exception:
            return None
        return None

    # -- loop ------------------------------------------------------------------------------
    def run(self) -> None:
        period = 1.0 / FRAME_HZ
        next_panel = next_trail = 0.0
        last_source, state, showing_history = None, None, False
        fps_t0, fps_n = time.monotonic(), 0
        while not self.stop_event.is_set():
            t = time.monotonic()
            if self._alive and self._model_stale:
                model = self._fetch_model()
                if model is not None:
                    self._model_stale = False
                    if self.scene is None or model != self.scene.model:
                        # A new root per build: a removed node and its successor never share a name.
                        self._builds += 1
                        with self.server.atomic():
                            if self.scene is not None:
                                self.scene.remove()
                            self.scene = RobotScene(self.server, model, root=f"/robot{self._builds}")
            with self._lock:
                raw, raw_at = self._latest, getattr(self, "_latest_at", None)
            online = self._alive and raw is not None
            stale = online and raw_at is not None and t - raw_at > STALE_S
            if not online:
                self.banner.content = "### Twin offline\nThe twin process is not running; this view reconnects by itself when it returns."
            elif stale and not self.banner.content.startswith("### State stale"):
                # A hung twin keeps its liveliness token: the state's age tells. (Set once, not per frame.)
                print(f"viewer: state stale (no state for over {STALE_S:.0f} s)", flush=True)
                self.banner.content = f"### State stale\nNo state for over {STALE_S:.0f} s: what you see is not live."
            with self._lock:
                seek = self._seek
            # What the view shows: a moment of the history (the dashboard's timeline), or live.
            source = seek if seek is not None else raw
            fresh = source is not last_source
            if fresh:  # parse a message once, not once per frame
                last_source = source
                state = seek["state"] if seek is not None else (json.loads(raw) if raw is not None else None)
                if self.scene is not None and (seek is not None or showing_history):
                    self.scene.draw_trail(seek.get("trail") or [] if seek is not None else self.scene.trail)
                showing_history = seek is not None
            if state is not None and self.scene is not None and (fresh or self.scene.posed is not state):
                self.scene.posed = state
                with self.server.atomic():
                    self.scene.update(state)
                    if self.follow.value:
                        self._follow(np.array(state["base"]["pos_m"][:2] + [0.8]))
                self.frames += 1
                fps_n += 1
            if self.scene is not None and t >= next_trail and seek is None and state is not None:
                self.scene.add_trail_point(state)
                next_trail = t + 0.2
            if state is not None and t >= next_panel and not stale:
                self._panel(state, online)
                self._show_course()
                next_panel = t + 1.0 / PANEL_HZ
            if t - fps_t0 >= 1.0:
                self.fps = fps_n / (t - fps_t0)
                fps_t0, fps_n = t, 0
            time.sleep(max(0.0, period - (time.monotonic() - t)))

    def _panel(self, s: dict, online: bool) -> None:
        self._paused = bool(s.get("paused"))
        roll = s["roll_rad"]
        contact = s["outrigger_contact"]
        limit = s["outrigger_limit_rad"]  # from the state (Table I), never a copy here
        if online:
            paused = "  **(paused)**" if self._paused else ""
            if s["mode"] == "fallen":
                self.banner.content = (f"### FALLEN (φ_b {roll:+.2f} rad)\nThe robot rolled past its outriggers; "
                                       "drive is off. Reset it from the dashboard.")
            else:
                env = s.get("envelope") or {}
                note = f"  \n*{' and '.join(env.get('limited', ()))} limited at this speed*" if env.get("limiting") else ""
                replay = "  \n**REPLAY** of a recording" if s.get("replay") else ""
                with self._lock:
                    seek = self._seek
                history = (f"  \n**history t = {seek['t']:.2f} s** (the dashboard's timeline; Live returns)"
                           if seek is not None else "")
                self.banner.content = f"### {s['mode']} · {s['gait']} · {s.get('controller', '')}{paused}{note}{replay}{history}"
        self.status.content = (
            f"V_ox **{s['v_ox_mps']:.2f} m/s** · δr **{s['delta_r_rad']:+.2f} rad**  \n"
            f"φ_b **{roll:+.3f} rad** of ±{limit:.3f} (outrigger){' **CONTACT**' if contact else ''}  \n"
            f"outrigger contacts since reset: {s['outrigger_events']}"
        )
        self.roll_bar.value = float(min(100.0, 100.0 * abs(roll) / limit))
        self.roll_bar.color = "red" if contact or abs(roll) > 0.8 * limit else "green"
        self.dials.content = phase_dials_svg(s)

    def close(self) -> None:
        for h in self._handles:
            try:
                h.undeclare()
            except Exception:
                pass
        self._bg.close()
        self.server.stop()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m web_panels.viewer", description=__doc__)
    p.add_argument("--host", default="127.0.0.1")
    p.add_argument("--port", type=int, default=8080)
    p.add_argument("--endpoint", default=DEFAULT_ENDPOINT)
    p.add_argument("--prefix", default=DEFAULT_PREFIX)
    args = p.parse_args(argv)
    try:
        viewer = Viewer(args.host, args.port, args.endpoint, args.prefix)
    except ValueError as exc:
        raise SystemExit(str(exc)) from None
    stop = lambda *_: viewer.stop_event.set()  # noqa: E731
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    print(f"viewer: {viewer.url}", flush=True)
    try:
        viewer.run()
    finally:
        viewer.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
