"""The twin process: `Twin` paced to wall time, talking only Zenoh (the design card's headless process).

Publishes `<prefix>/state` at `rate_hz` (100 Hz), `<prefix>/events`; listens to
`<prefix>/cmd/{rider,remote,sim}`; answers `<prefix>/model`; holds the
liveliness token `<prefix>/alive/twin`. A command that fails validation is
rejected with an event saying why; the loop never stops on input.

Commands are a dead-man's handle: a rider or remote command that asks for
anything (throttle, steer, lean, P1yd) must be refreshed within 0.5 s, or the
watchdog returns it to neutral (steer 0, lean 0, P1yd 0, and throttle 0 after
a brake: the rider's grip is pushed at control.watchdog.BRAKE_GRIP until V_ox is under
0.05 m/s; the remote's speed request of 0 brakes by itself), so the robot
brakes to standstill and keeps its balance, and says so on events.

The watchdog counts wall time, also at `--speed` > 1: it guards against a client that
died (a closed tab, a killed script), and a client's silence is wall time. At --speed 4 the
robot therefore runs 2 simulated seconds on a dead client's last command before braking;
a client streaming at 20 Hz wall is never mistaken for dead at any speed.
"""

from __future__ import annotations

import json
import logging
import threading
import time

import zenoh
from pydantic import ValidationError

from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX, STATE_RATE_HZ, Topics, encode, zenoh_config
from twin.campaign.trace import TICK_S, InputTrace, Plant
from twin.contract import state_schema
from twin.commands import SCHEMA_VERSION, CourseCommand, GainsCommand, RemoteCommand, RiderCommand, SimCommand, error_text
from twin.courses import load as load_course
from twin.courses.score import LapScorer, footprint_m
from control.gains import check_stable
from control.watchdog import DeadMan
from twin.limits import COMMAND_MAX_BYTES, WATCHDOG_S
from twin.ratelimit import TokenBucket
from twin.model_export import export_model
from control.config import CONTROLLERS, LOCOMOTION_LAWS, ControlConfig
from twin.plant import PlantGone
from twin.twin import PLANTS, Twin

log = logging.getLogger("twin.service")
WATCHDOG_RANGE_S = (0.1, 60.0)
PENDING_KEYS_MAX = 16  # distinct command keys held between two ticks (there are three real ones)
REJECTION_EVENTS_PER_S = 50.0
REJECTION_LOGS_PER_S = 2.0


def _source(sample) -> str:
    """Who sent a command: the API tags its puts with a Zenoh attachment ("rest", "ws"); else "zenoh"."""
    att = sample.attachment
    if att is None:
        return "zenoh"
    try:
        tag = att.to_bytes().decode()
    except (UnicodeDecodeError, AttributeError):
        return "zenoh"
    return tag if tag in ("rest", "ws", "scenario") else "zenoh"


RateBudget = TokenBucket  # rejection events and logs at a bounded rate (twin/ratelimit.py)


class TwinService:
    def __init__(
        self,
        endpoint: str = DEFAULT_ENDPOINT,
        prefix: str = DEFAULT_PREFIX,
        speed: float = 1.0,
        rate_hz: float = STATE_RATE_HZ,
        rider: bool = True,
        terrain: str = "flat",
        seed: int = 0,
        vef: bool = True,
        watchdog_s: float = WATCHDOG_S,
        plant: str = "inprocess",
        law: str = "paper",
        controller: str = "protected",
    ) -> None:
        if not (WATCHDOG_RANGE_S[0] <= watchdog_s <= WATCHDOG_RANGE_S[1]):
            raise ValueError(f"watchdog_s must be in {list(WATCHDOG_RANGE_S)}")
        self.watchdog_s = watchdog_s
        if not (0.05 <= speed <= 100.0):
            raise ValueError("speed must be in [0.05, 100]")
        if not (10.0 <= rate_hz <= 1000.0):
            raise ValueError("rate_hz must be in [10, 1000]")
        self.topics = Topics(prefix)
        self.speed = speed
        self.dt_s = 1.0 / rate_hz
        self.terrain, self.seed, self.vef = terrain, seed, vef
        if plant not in PLANTS:
            raise ValueError(f"plant must be one of {list(PLANTS)}")
        self.plant, self.endpoint = plant, endpoint
        if law not in LOCOMOTION_LAWS:
            raise ValueError(f"law must be one of {list(LOCOMOTION_LAWS)}")
        self.law = law
        if controller not in CONTROLLERS:
            raise ValueError(f"controller must be one of {list(CONTROLLERS)}")
        if law == "front_rear" and controller != "protected":
            raise ValueError("law 'front_rear' runs with the protected controller only")
        self.controller = controller
        self.paused = False
        # Bounded: per key (channel) only the latest command since the last tick is kept, so a
        # flood costs a dict store per message, never a backlog (issue 14, floods).
        self._pending: dict[str, tuple[bytes, float, str]] = {}
        self._pending_lock = threading.Lock()
        self._log_budget = RateBudget(REJECTION_LOGS_PER_S)
        self._event_budget = RateBudget(REJECTION_EVENTS_PER_S)
        self.deadman = DeadMan(watchdog_s)  # the dead-man's handle (control/watchdog.py)
        self.stop_event = threading.Event()
        self.session = zenoh.open(zenoh_config(listen=[endpoint]))
        self._build_twin(rider)  # after the session: a plant process connects to its router
        self._pub_state = self.session.declare_publisher(self.topics.state)
        self._pub_events = self.session.declare_publisher(self.topics.events)
        self._sub = self.session.declare_subscriber(self.topics.cmd_any, self._on_command)
        self._queryable = self.session.declare_queryable(self.topics.model, self._on_model_query)
        self._schema_payload = encode(state_schema())
        self._schema_queryable = self.session.declare_queryable(self.topics.schema, self._on_schema_query)
        self._gains_queryable = self.session.declare_queryable(self.topics.gains, self._on_gains_query)
        self._trace_queryable = self.session.declare_queryable(self.topics.trace, self._on_trace_query)
        self._pub_accepted = self.session.declare_publisher(self.topics.accepted)
        self._pub_course = self.session.declare_publisher(self.topics.course)
        self._token = self.session.liveliness().declare_token(self.topics.alive_twin)
        self.stats = {"published": 0, "late_ticks": 0, "rejected": 0, "rtf": 0.0, "superseded": 0, "dropped_keys": 0}

    # -- twin -----------------------------------------------------------------------------
    def _build_twin(self, rider: bool) -> None:
        old = getattr(self, "twin", None)
        if old is not None:
            old.close()  # a plant process goes with its twin
        self.twin = Twin(rider=rider, vef=self.vef, terrain=self.terrain, seed=self.seed, plant=self.plant,
                         control=ControlConfig(locomotion_law=self.law, controller=self.controller),
                         plant_session=self.session if self.plant == "process" else None, plant_endpoint=self.endpoint,
                         plant_prefix=self.topics.prefix)
        # The input trace of this plant (twin/campaign/trace.py): every command the twin applied,
        # at the tick it applied it, so that any run (and any recording) can be re-simulated.
        self.trace = InputTrace(Plant(rider=rider, terrain=self.terrain, seed=self.seed, vef=self.vef, law=self.law,
                                      controller=self.controller), 0.0,
                                meta={"source": "service"})
        self.tick = 0
        self._last_traced: dict = {}
        if old is not None:  # tuned gains survive a switch to or from the riderless robot
            sched = self.twin.controller.gain_schedule
            sched.start = sched.target = sched.current = old.controller.gain_schedule.target
        self._model_payload = encode(export_model(self.twin.model))
        self.footprint = footprint_m(self.twin.model)  # the course scorer's outline of the robot
        self._end_lap("a new plant")

    # -- Zenoh callbacks: never block, never call Zenoh (they run on Zenoh's own threads) ---
    def _on_command(self, sample) -> None:
        key = str(sample.key_expr)
        with self._pending_lock:
            if key in self._pending:
                self.stats["superseded"] += 1  # the latest command per channel and tick wins
            elif len(self._pending) >= PENDING_KEYS_MAX:
                self.stats["dropped_keys"] += 1  # a flood of made-up keys: bounded too
                return
            self._pending[key] = (sample.payload.to_bytes(), time.monotonic(), _source(sample))

    def _on_model_query(self, query) -> None:
        query.reply(self.topics.model, self._model_payload)

    def _on_schema_query(self, query) -> None:
        query.reply(self.topics.schema, self._schema_payload)

    def _on_gains_query(self, query) -> None:
        """A gains request that wants an answer (POST /api/gains): checked here, applied by the loop."""
        raw = query.payload.to_bytes() if query.payload is not None else b"{}"
        try:
            if len(raw) > COMMAND_MAX_BYTES:
                raise ValueError(f"payload of {len(raw)} bytes exceeds {COMMAND_MAX_BYTES}")
            data = json.loads(raw)
            ctrl = self.twin.controller
            if data == {"reset": True}:
                target = ctrl.gain_schedule.default
            else:
                target = ctrl.gain_schedule.target.replace(**GainsCommand.model_validate(data).changes())
                g = ctrl.geometry
                check_stable(target, g.omega_rps, g.l_m, g.l_f_m)
        except ValidationError as exc:
            query.reply(self.topics.gains, encode({"accepted": False, "error": error_text(exc)}))
            return
        except ValueError as exc:  # UnstableGains, malformed JSON
            query.reply(self.topics.gains, encode({"accepted": False, "error": str(exc)}))
            return
        with self._pending_lock:
            self._pending[self.topics.cmd_gains] = (raw, time.monotonic(), "rest")
        query.reply(self.topics.gains, encode({"accepted": True, "gains": target.as_dict()}))

    def _on_trace_query(self, query) -> None:
        """The input trace so far (a recording stores it; `twin-scenario replay` re-simulates it)."""
        doc = self.trace.to_json()
        doc["duration_s"] = self.tick * TICK_S
        query.reply(self.topics.trace, encode(doc))

    def _applied(self, channel: str, payload: dict, source: str) -> None:
        """A command the twin applied: into the input trace, and on `<prefix>/accepted` with its source.

        The trace keeps a rider or remote command only when it differs from the channel's last one:
        a held control is resent at 20 Hz and re-applying the same values changes nothing, so a
        day of riding does not grow the trace by a command every 50 ms."""
        if channel not in ("rider", "remote") or self._last_traced.get(channel) != payload:
            self.trace.record(self.tick, channel, payload)
            self._last_traced[channel] = payload
        if channel == "reset":
            self._last_traced.clear()  # a reset returns the inputs to neutral
        self._pub_accepted.put(encode({"schema": SCHEMA_VERSION, "tick": self.tick, "t": float(self.twin.time_s),
                                       "channel": channel, "payload": payload, "source": source}))

    # -- events ---------------------------------------------------------------------------
    def event(self, kind: str, **fields) -> None:
        payload = {"schema": SCHEMA_VERSION, "type": kind, "t": float(self.twin.time_s), "wall_time": time.time()}
        payload.update(fields)
        self._pub_events.put(encode(payload))
        if kind in ("rejected", "watchdog", "nonfinite_reset"):
            skipped = self._log_budget.take(time.monotonic())
            if skipped is not None:
                log.info("event %s%s", payload, f" ({skipped} like it not logged)" if skipped else "")

    def _reject(self, key: str, reason: str) -> None:
        self.stats["rejected"] += 1
        # Rejections are published and logged at a bounded rate; the count of those left out
        # goes with the next one that is (a flood of bad input must not flood the log or the bus).
        skipped = self._event_budget.take(time.monotonic())
        if skipped is not None:
            self.event("rejected", topic=key, reason=reason, **({"suppressed_before": skipped} if skipped else {}))

    # -- commands -------------------------------------------------------------------------
    def _handle(self, key: str, raw: bytes, received: float, source: str = "zenoh") -> None:
        if len(raw) > COMMAND_MAX_BYTES:
            return self._reject(key, f"payload of {len(raw)} bytes exceeds {COMMAND_MAX_BYTES}")
        try:
            data = json.loads(raw)
        except (ValueError, UnicodeDecodeError) as exc:
            return self._reject(key, f"malformed JSON: {exc}")
        if not isinstance(data, dict):
            return self._reject(key, f"payload must be a JSON object, got {type(data).__name__}")
        try:
            if key == self.topics.cmd_rider:
                cmd = RiderCommand.model_validate(data)
                self.twin.set_rider(lean_rad=cmd.lean_rad, throttle=cmd.throttle, steer=cmd.steer)
                self._applied("rider", {"lean_rad": cmd.lean_rad, "throttle": cmd.throttle, "steer": cmd.steer}, source)
                active = bool(cmd.lean_rad or cmd.throttle or cmd.steer)
                self.deadman.heard("rider", active, received)
            elif key == self.topics.cmd_remote:
                cmd = RemoteCommand.model_validate(data)
                self.twin.set_remote(p1yd_m=cmd.p1yd_m, throttle=cmd.throttle, steer=cmd.steer, enabled=cmd.enabled)
                self._applied("remote", {"p1yd_m": cmd.p1yd_m, "throttle": cmd.throttle, "steer": cmd.steer, "enabled": cmd.enabled}, source)
                active = bool(cmd.p1yd_m or cmd.throttle or cmd.steer)
                self.deadman.heard("remote", active, received)
            elif key == self.topics.cmd_sim:
                self._sim(SimCommand.model_validate(data), source)
            elif key == self.topics.cmd_course:
                self._course(CourseCommand.model_validate(data), source)
            elif key == self.topics.cmd_gains:
                changes = None if data == {"reset": True} else GainsCommand.model_validate(data).changes()
                gains = self.twin.reset_gains() if changes is None else self.twin.set_gains(**changes)
                self._applied("gains", {"reset": True} if changes is None else changes, source)
                self.event("gains", gains=gains)
            else:
                return self._reject(key, "unknown command topic")
        except ValidationError as exc:
            return self._reject(key, error_text(exc))
        except ValueError as exc:
            return self._reject(key, str(exc))

    # -- courses (twin/courses/) --------------------------------------------------------------
    def _course(self, cmd: CourseCommand, source: str) -> None:
        """Start a lap (the robot reset to the start line, the scorer from now) or stop it."""
        if cmd.action == "stop":
            self._end_lap("stopped")
            return
        course = load_course(cmd.name)
        self.twin.reset()
        self._applied("reset", {}, source)
        self.deadman.reset()
        self.lap = LapScorer(course, self.footprint, t0_s=float(self.twin.time_s))
        self._course_published = -1.0
        self.event("course_start", course=course.name)
        self._publish_course()

    def _end_lap(self, why: str) -> None:
        """No lap any more (stopped, a reset, a new plant): said once on the course topic."""
        if getattr(self, "lap", None) is not None:
            name = self.lap.course.name
            self.lap = None
            self.event("course_stop", course=name, reason=why)
            self._pub_course.put(encode({"schema": SCHEMA_VERSION, "active": False, "course": None, "reason": why}))
        self.lap = None

    def _score_lap(self, state: dict) -> None:
        """The lap's scorer on this tick's truth; its events on `events`, its score on `course`."""
        if self.lap is None:
            return
        pos = state["base"]["pos_m"]
        events = self.lap.update(float(state["t"]), pos[0], pos[1], state["yaw_rad"], state["v_ox_mps"])
        for ev in events:
            kind = ev.pop("type")
            self.event(kind, course=self.lap.course.name, **ev)
        if events or state["t"] - self._course_published >= 0.1:
            self._publish_course()

    def _publish_course(self) -> None:
        self._course_published = float(self.twin.time_s)
        self._pub_course.put(encode({"schema": SCHEMA_VERSION, "active": not self.lap.over, "t": float(self.twin.time_s),
                                     **self.lap.result()}))

    def _sim(self, cmd: SimCommand, source: str = "zenoh") -> None:
        if cmd.action == "reset":
            self._end_lap("reset")
            if cmd.rider is not None and cmd.rider != self.twin.rider_present:
                self._build_twin(cmd.rider)  # a new plant: a new input trace
            else:
                self.twin.reset()
                self._applied("reset", {}, source)
            self.deadman.reset()
            self.event("reset", rider=self.twin.rider_present)
        elif cmd.action == "pause":
            self.paused = True
            self.event("paused")
        elif cmd.action == "resume":
            self.paused = False
            self.event("resumed")
        elif cmd.action == "push":
            push = cmd.push()
            self.twin.push(push.force_n, push.duration_s)
            self._applied("push", {"force_n": list(push.force_n), "duration_s": push.duration_s}, source)
            self.event("push", force_n=push.force_n, duration_s=push.duration_s)
        elif cmd.action == "support":
            enabled = True if cmd.enabled is None else cmd.enabled
            self.twin.set_support(enabled)
            self._applied("support", {"requested": enabled}, source)
            self.event("support", enabled=enabled)

    def _watchdogs(self, now: float) -> None:
        for source in self.deadman.expired(now, self.twin.rider_present):
            if source == "rider" and self.twin.rider_present:
                self.twin.set_rider(0.0, 0.0, 0.0)
                self._applied("rider", {"lean_rad": 0.0, "throttle": 0.0, "steer": 0.0}, "watchdog")
            elif source == "remote":
                enabled = self.twin.remote.enabled and not self.twin.rider_present
                self.twin.set_remote(0.0, 0.0, 0.0, enabled=enabled)
                self._applied("remote", {"p1yd_m": 0.0, "throttle": 0.0, "steer": 0.0, "enabled": enabled}, "watchdog")
            self.event("watchdog", source=source, reason=f"no {source} command for {self.watchdog_s:g} s: throttle, steer, lean and P1yd set to 0")

    def _brake_to_stop(self, state: dict) -> None:
        throttle = self.deadman.rider_grip(state["v_ox_mps"], self.twin.rider_present)
        if throttle is None:
            return
        if self.twin.rider_input.throttle != throttle or self.twin.rider_input.lean_rad or self.twin.rider_input.steer:
            self.twin.set_rider(0.0, throttle, 0.0)
            self._applied("rider", {"lean_rad": 0.0, "throttle": throttle, "steer": 0.0}, "watchdog")

    # -- loop -----------------------------------------------------------------------------
    def publish_state(self, state: dict) -> None:
        state["paused"] = self.paused
        state["speed"] = self.speed
        state["rtf"] = self.stats["rtf"]
        state["wall_time"] = time.time()
        self._pub_state.put(encode(state))
        self.stats["published"] += 1

    def run(self, duration_s: float | None = None) -> None:
        """Run until stop_event (or duration_s of wall time)."""
        self.event("started", rider=self.twin.rider_present, speed=self.speed)
        wall0 = time.monotonic()
        tick = 0
        rtf_wall, rtf_sim = wall0, self.twin.time_s
        while not self.stop_event.is_set():
            now = time.monotonic()
            if duration_s is not None and now - wall0 >= duration_s:
                break
            with self._pending_lock:
                pending, self._pending = self._pending, {}
            for key, (raw, received, source) in pending.items():
                try:
                    self._handle(key, raw, received, source)
                except PlantGone:
                    raise  # not the input's fault: the plant process is gone (twin/__main__.py)
                except Exception as exc:  # never let input stop the loop
                    log.exception("command handling failed")
                    self._reject(key, f"internal error: {exc}")
            self._watchdogs(now)
            if not self.paused:
                state = self.twin.step(self.dt_s)
                self.tick += 1
                self._brake_to_stop(state)
                self._score_lap(state)
            else:
                state = self.twin.state()
            for ev in self.twin.drain_events():
                kind = ev.pop("type")
                ev.pop("t", None)
                self.event(kind, **ev)
            self.publish_state(state)
            if now - rtf_wall >= 1.0:
                self.stats["rtf"] = (self.twin.time_s - rtf_sim) / (now - rtf_wall)
                rtf_wall, rtf_sim = now, self.twin.time_s
            tick += 1
            target = wall0 + tick * self.dt_s / self.speed
            delay = target - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            elif delay < -0.2:  # too far behind: drop the backlog rather than run in a burst
                self.stats["late_ticks"] += 1
                wall0 += -delay
            if self.paused:
                rtf_sim = self.twin.time_s

    def close(self) -> None:
        for handle in (self._token, self._queryable, self._schema_queryable, self._gains_queryable, self._trace_queryable,
                       self._pub_accepted, self._pub_course, self._sub, self._pub_state, self._pub_events):
            try:
                handle.undeclare()
            except Exception:  # already gone at interpreter exit
                pass
        self.twin.close()
        self.session.close()
