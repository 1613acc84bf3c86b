"""The FastAPI app: REST and WebSocket over the twin's Zenoh topics, and the dashboard page."""

from __future__ import annotations

import asyncio
import hmac
import json
import threading
import time
from pathlib import Path
from urllib.parse import urlsplit
from typing import Annotated, Literal, Optional

from fastapi import Depends, FastAPI, Header, HTTPException, Query, Request, WebSocket, WebSocketDisconnect
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, RedirectResponse, Response
from fastapi.staticfiles import StaticFiles
from pydantic import BaseModel, Field

from server.bridge import ZenohBridge
from server.recorder import Recorder, window_mcap
from server.guard import LOOPBACK_NAMES, RATE_PER_S, LoopbackGuard
from server.lease import DRIVER_PATTERN, HEADER as LEASE_HEADER, ControlLease, LeaseRefused
from twin.commands import CourseStart, ReplaySeek, ViewSeek, EmptyCommand, GainsCommand, PushCommand, RemoteCommand, ResetCommand, RiderCommand, SupportCommand, error_text
from control.config import DriveConfig, GaitConfig
from twin.contract import state_schema
from twin.limits import LEAN_RANGE_RAD, P1YD_RANGE_M, PUSH_DURATION_RANGE_S, PUSH_FORCE_MAX_N, UNIT_RANGE, WATCHDOG_S

DEFAULT_RECORD_DIR = "recordings"
HISTORY_MAX_STATES = 20000  # per history request (about 40 MB of JSON at most); longer windows come downsampled
WS_SUBPROTOCOL = "koraidon"
WS_TOKEN_PREFIX = "koraidon.token."
STATIC_DIR = Path(__file__).resolve().parents[1] / "web_panels" / "static"
WS_RATE_RANGE_HZ = (1.0, 100.0)
WS_MESSAGES_PER_S = 10  # {"rate_hz": x} changes a client may send per second


def loopback_http_url(url: str | None) -> str | None:
    """The viewer's URL (announced on Zenoh) only if it is http(s) on a loopback host, else None:
    the dashboard embeds it, and a foreign URL there would frame any site in our page."""
    if not url:
        return None
    try:
        parts = urlsplit(url)
        host = parts.hostname
        parts.port  # noqa: B018 (raises on a malformed port)
    except ValueError:
        return None
    if parts.scheme not in ("http", "https") or host not in LOOPBACK_NAMES or parts.username or parts.password:
        return None
    return url


class Health(BaseModel):
    twin: Literal["online", "offline"]
    state_age_s: Optional[float]
    viewer_url: Optional[str] = None
    paused: Optional[bool] = None
    rider_present: Optional[bool] = None
    replay: bool = False  # the state comes from twin-replay (a recording), not a live twin


class ErrorBody(BaseModel):
    """Every refusal: what went wrong, in words."""

    detail: str


class ValidationItem(BaseModel):
    loc: list[str]
    msg: str
    type: str


class ValidationFailed(BaseModel):
    """422: `detail` names each bad field in one sentence; `errors` lists them (the input itself is left out)."""

    detail: str
    errors: list[ValidationItem]


class Unprocessable(Exception):
    """A request valid for its schema that the service still cannot take (an unstable gain set):
    answered 422 in the shape of every other 422 here (ValidationFailed)."""

    def __init__(self, loc: list[str], msg: str, kind: str) -> None:
        super().__init__(msg)
        self.item = {"loc": loc, "msg": msg, "type": kind}


def _doc(status: int, text: str, model=ErrorBody) -> dict:
    return {status: {"model": model, "description": text}}


# What the guard (server/guard.py) and the routes answer besides 200, documented on every route.
_GUARD = {**_doc(421, "the Host header is not this service's (DNS rebinding)"),
          **_doc(429, f"over {RATE_PER_S:g} requests per second from this client (Retry-After: 1)"),
          **_doc(401, "the service has a token and the request does not carry it")}
_WRITE = {**_GUARD, **_doc(403, "a cross-origin request (a foreign Origin header)"),
          **_doc(400, "the body is not UTF-8 text"), **_doc(413, "a body over 64 KiB"), **_doc(415, "Content-Type is not application/json (also for an empty {})"),
          **_doc(422, "a field is missing, of the wrong type, not finite or out of range", ValidationFailed),
          **_doc(503, "the twin is offline")}
_COMMAND = {**_WRITE, **_doc(409, "not possible now (a rider command while riderless, or the remote with a rider)")}


class Accepted(BaseModel):
    accepted: bool = True
    topic: str
    command: dict


# [lo, hi] (a plain list: FastAPI's response schema of a tuple is an `items` array, not valid OpenAPI 3.1)
Range = Annotated[list[float], Field(min_length=2, max_length=2, description="[lo, hi]")]


class Limits(BaseModel):
    lean_rad: Range = list(LEAN_RANGE_RAD)
    throttle: Range = list(UNIT_RANGE)
    steer: Range = list(UNIT_RANGE)
    p1yd_m: Range = list(P1YD_RANGE_M)
    push_force_max_n: float = PUSH_FORCE_MAX_N
    push_duration_s: Range = list(PUSH_DURATION_RANGE_S)
    ws_rate_hz: Range = list(WS_RATE_RANGE_HZ)
    watchdog_s: float = WATCHDOG_S
    gait_threshold_mps: float = Field(GaitConfig().v_th_mps, description="Table II's v_th: trot below, gallop above")
    remote_speed_max_mps: float = Field(DriveConfig().remote_speed_max_mps, description="the remote's throttle 1.0")


class ControlsStatus(BaseModel):
    holder: Literal["you", "other", "none"]
    idle_s: Optional[float] = Field(None, description="since the holder's last command, s")
    take_over_after_s: float
    can_take_over: bool
    shared: bool = Field(False, description="--shared-controls: no lease, the last command wins")


class CourseList(BaseModel):
    courses: list[dict] = Field(description="twin/courses/*.json with `model_rider`: per controller the model riders' "
                                            "completion and median lap time (docs/OPERABILITY.md)")


MODEL_RIDERS_FILE = Path(__file__).resolve().parents[1] / "twin" / "courses" / "model_riders.json"


def courses_with_model_riders() -> list[dict]:
    """The course files, each with the model riders' figures from docs/operability.py (none if not measured)."""
    from twin.courses import COURSES, load

    try:
        figures = json.loads(MODEL_RIDERS_FILE.read_text())
    except (OSError, ValueError):
        figures = {}
    return [{**load(name).to_dict(), "model_rider": figures.get(name, {})} for name in COURSES]


def create_app(bridge: ZenohBridge, token: str | None = None, host: str | None = None,
               record_dir: str | None = None, record_now: bool = False, shared_controls: bool = False) -> FastAPI:
    """The API. `host`: the address it is bound to, allowed as a Host header beside loopback (server/guard.py)."""
    app = FastAPI(
        title="Koraidon twin API",
        version="1",
        description="Drive the simulated rideable two-wheeled quadruped robot. Commands are a dead-man's "
        "handle: resend rider/remote commands at 2 Hz or more, or the twin's 0.5 s watchdog returns them to neutral.",
    )
    topics = bridge.topics
    # The guard learns the POST routes at the first request (they are declared below), so that a
    # POST to a GET route gets FastAPI's 405 rather than a content-type complaint.
    app.add_middleware(LoopbackGuard, configured_host=host,
                       post_paths=lambda: {r.path for r in app.routes if "POST" in getattr(r, "methods", ())})

    def check_token(request: Request) -> None:
        """With a token set, every /api route needs it (Authorization: Bearer, or X-Koraidon-Token)."""
        if token is None:
            return
        got = request.headers.get("authorization", "").removeprefix("Bearer ").strip() or request.headers.get("x-koraidon-token", "")
        if not hmac.compare_digest(got.encode(), token.encode()):
            raise HTTPException(401, "missing or wrong token (Authorization: Bearer <token>)")

    guarded = [Depends(check_token)]

    # One driver at a time among the dashboards (server/lease.py); scripts without the header are not leased.
    lease = ControlLease()

    def driver_of(request: Request) -> str | None:
        raw = request.headers.get(LEASE_HEADER)
        if raw is None:
            return None
        try:
            return ControlLease.check_id(raw)
        except ValueError as e:
            raise Unprocessable(["header", LEASE_HEADER], str(e), "value_error") from None

    def holds_controls(request: Request) -> None:
        driver = driver_of(request)
        if driver is None or shared_controls:
            return
        try:
            lease.command(driver)
        except LeaseRefused as e:
            raise HTTPException(409, str(e)) from None

    driving = guarded + [Depends(holds_controls)]

    def require_online() -> dict:
        state = bridge.state()
        if not bridge.online() or state is None:
            raise HTTPException(503, "twin offline: no live twin on Zenoh (is `python -m twin` running?)")
        return state

    @app.exception_handler(RequestValidationError)
    async def _validation(request: Request, exc: RequestValidationError):
        # The offending input is left out: a NaN or a 400-digit number cannot be re-encoded as JSON.
        errors = [{"loc": [str(x) for x in e.get("loc", ())], "msg": str(e.get("msg")), "type": str(e.get("type"))} for e in exc.errors()]
        return JSONResponse(status_code=422, content={"detail": error_text(exc), "errors": errors})

    @app.exception_handler(Unprocessable)
    async def _unprocessable(request: Request, exc: Unprocessable):
        return JSONResponse(status_code=422, content={"detail": exc.item["msg"], "errors": [exc.item]})

    @app.get("/api/health", response_model=Health, tags=["status"], dependencies=guarded, responses=_GUARD)
    def health() -> Health:
        """Online when the twin's liveliness token is up and its last state is under 1 s old."""
        state = bridge.state()
        online = bridge.online()
        return Health(
            twin="online" if online else "offline",
            state_age_s=bridge.state_age_s(),
            viewer_url=loopback_http_url(bridge.viewer_url()),
            paused=state.get("paused") if state else None,
            rider_present=state["rider"]["present"] if state else None,
            replay=bool(state.get("replay")) if state else False,
        )

    @app.get("/api/state", tags=["status"], dependencies=guarded, responses={**_GUARD, **_doc(503, "the twin is offline")})
    def state() -> dict:
        """The latest state published on `koraidon/state` (fields: twin/README.md)."""
        return require_online()

    @app.get("/api/limits", response_model=Limits, tags=["status"], dependencies=guarded, responses=_GUARD)
    def limits() -> Limits:
        """The accepted range of every command field."""
        return Limits()

    @app.get("/api/schema", tags=["status"], dependencies=guarded, responses=_GUARD)
    def schema() -> dict:
        """The JSON Schema of the state (`/api/state`, `/ws/state`, Zenoh `koraidon/state`); also on `koraidon/schema`."""
        return state_schema()

    @app.get("/api/events", tags=["status"], dependencies=guarded,
             responses={**_GUARD, **_doc(422, "after_seq or limit out of range", ValidationFailed)})
    def events(after_seq: int = Query(0, ge=0), limit: int = Query(100, ge=1, le=500)) -> list:
        """Recent events (mode / gait changes, outrigger contacts, rejected commands, watchdog)."""
        return bridge.recent_events(after_seq, limit)

    def _send(key: str, payload: dict) -> Accepted:
        bridge.put(key, payload)
        return Accepted(topic=key, command=payload)

    @app.post("/api/rider", response_model=Accepted, tags=["commands"], dependencies=driving, responses=_COMMAND)
    def rider(cmd: RiderCommand) -> Accepted:
        """Rider lean (rad), throttle and steer ([-1, 1]). Resend at >= 2 Hz while held."""
        state = require_online()
        if not state["rider"]["present"]:
            raise HTTPException(409, "the twin is riderless: use /api/remote, or reset with a rider")
        return _send(topics.cmd_rider, cmd.model_dump(exclude={"schema_"}))

    @app.post("/api/remote", response_model=Accepted, tags=["commands"], dependencies=driving, responses=_COMMAND)
    def remote(cmd: RemoteCommand) -> Accepted:
        """Wireless controller of the riderless robot: P1yd (m), throttle, steer, enabled."""
        state = require_online()
        if cmd.enabled and state["rider"]["present"]:
            raise HTTPException(409, "a rider is on the robot: the wireless controller drives the riderless robot only")
        return _send(topics.cmd_remote, cmd.model_dump(exclude={"schema_"}))

    @app.post("/api/sim/reset", response_model=Accepted, tags=["sim"], dependencies=driving, responses=_WRITE)
    def reset(cmd: ResetCommand) -> Accepted:
        """Back to standstill (`{}`); `{"rider": false}` switches to the riderless robot (and true back)."""
        require_online()
        payload = {"action": "reset"}
        if cmd.rider is not None:
            payload["rider"] = cmd.rider
        return _send(topics.cmd_sim, payload)

    @app.post("/api/sim/pause", response_model=Accepted, tags=["sim"], dependencies=driving, responses=_WRITE)
    def pause(cmd: EmptyCommand) -> Accepted:
        """Freeze the simulation (body `{}`)."""
        require_online()
        return _send(topics.cmd_sim, {"action": "pause"})

    @app.post("/api/sim/resume", response_model=Accepted, tags=["sim"], dependencies=driving, responses=_WRITE)
    def resume(cmd: EmptyCommand) -> Accepted:
        """Run again (body `{}`)."""
        require_online()
        return _send(topics.cmd_sim, {"action": "resume"})

    @app.post("/api/sim/push", response_model=Accepted, tags=["sim"], dependencies=driving, responses=_WRITE)
    def push(cmd: PushCommand) -> Accepted:
        """A force on the trunk (N, world frame) for duration_s; each component within +-2000 N (the schema says all)."""
        require_online()
        return _send(topics.cmd_sim, {"action": "push", "force_n": cmd.force_n, "duration_s": cmd.duration_s})

    @app.post("/api/sim/support", response_model=Accepted, tags=["sim"], dependencies=driving, responses=_WRITE)
    def support(cmd: SupportCommand) -> Accepted:
        """Support posture (limbs to the ground) for mounting and dismounting, at standstill."""
        require_online()
        return _send(topics.cmd_sim, {"action": "support", "enabled": cmd.enabled})

    # -- courses (twin/courses/): the geometry, a lap started or stopped, its score ---------
    course_docs = courses_with_model_riders()

    @app.get("/api/courses", response_model=CourseList, tags=["courses"], dependencies=guarded, responses=_GUARD)
    def courses() -> CourseList:
        """Every course: cones, gates, finish, bounds, stop box, the racing line, and the model riders' figures
        (docs/OPERABILITY.md)."""
        return CourseList(courses=course_docs)

    @app.get("/api/course", tags=["courses"], dependencies=guarded, responses=_GUARD)
    def course_status() -> dict:
        """The lap in progress or last finished (as on `koraidon/course`), or {"active": false} without one."""
        return bridge.course() or {"schema": 1, "active": False, "course": None}

    @app.post("/api/course/start", response_model=Accepted, tags=["courses"], dependencies=driving, responses=_COMMAND)
    def course_start(cmd: CourseStart) -> Accepted:
        """Start a lap: the robot is reset to the course's start line and the lap timer runs from then."""
        state = require_online()
        if not state["rider"]["present"]:
            raise HTTPException(409, "the courses are ridden with a rider: reset with a rider first")
        return _send(topics.cmd_course, {"action": "start", "name": cmd.name})

    @app.post("/api/course/stop", response_model=Accepted, tags=["courses"], dependencies=driving, responses=_WRITE)
    def course_stop(cmd: EmptyCommand) -> Accepted:
        """Leave course mode (body `{}`): the robot stays where it is."""
        require_online()
        return _send(topics.cmd_course, {"action": "stop"})

    # -- the controls' lease (server/lease.py) ----------------------------------------------
    @app.get("/api/controls", response_model=ControlsStatus, tags=["controls"], dependencies=guarded, responses=_GUARD)
    def controls(request: Request) -> ControlsStatus:
        """Who holds the controls, seen by this dashboard (its X-Koraidon-Driver header): you, other or none."""
        return ControlsStatus(**lease.status(driver_of(request)), shared=shared_controls)

    @app.post("/api/controls/take", response_model=ControlsStatus, tags=["controls"], dependencies=guarded, responses=_COMMAND)
    def controls_take(cmd: EmptyCommand, driver: Annotated[str, Header(
            alias=LEASE_HEADER, pattern=DRIVER_PATTERN, description="this dashboard's driver id (8-64 letters, digits, - or _)")]) -> ControlsStatus:
        """Take the controls (body `{}`): granted when nobody holds them or the holder has been idle for 3 s."""
        try:
            lease.take(driver)
        except LeaseRefused as e:
            raise HTTPException(409, str(e)) from None
        return ControlsStatus(**lease.status(driver), shared=shared_controls)

    @app.post("/api/controls/release", response_model=ControlsStatus, tags=["controls"], dependencies=guarded, responses=_WRITE)
    def controls_release(request: Request, cmd: EmptyCommand) -> ControlsStatus:
        """Let go of the controls (body `{}`): another dashboard may take them at once."""
        driver = driver_of(request)
        if driver is not None:
            lease.release(driver)
        return ControlsStatus(**lease.status(driver), shared=shared_controls)

    @app.websocket("/ws/state")
    async def ws_state(ws: WebSocket, rate_hz: float = 30.0, token_q: Optional[str] = Query(None, alias="token")):
        """Streams the latest state at rate_hz (1-100, default 30). Send {"rate_hz": x} to change it.

        With a token set: a browser offers it as the subprotocol `koraidon.token.<hex of the token>`
        beside `koraidon` (a WebSocket cannot carry an Authorization header, and a URL ends up in
        logs and history); scripts may use ?token=.
        """
        offered = [p.strip() for p in ws.headers.get("sec-websocket-protocol", "").split(",") if p.strip()]
        got = token_q or ""
        for p in offered:
            if p.startswith(WS_TOKEN_PREFIX):
                try:
                    got = bytes.fromhex(p[len(WS_TOKEN_PREFIX):]).decode()
                except ValueError:
                    got = ""
        # Accept first, then close with a reason, so that a browser can tell the user why.
        await ws.accept(subprotocol=WS_SUBPROTOCOL if WS_SUBPROTOCOL in offered else None)
        if token is not None and not (got and hmac.compare_digest(got.encode(), token.encode())):
            await ws.close(code=1008, reason="missing or wrong token")
            return
        if not (WS_RATE_RANGE_HZ[0] <= rate_hz <= WS_RATE_RANGE_HZ[1]):
            await ws.close(code=1008, reason=f"rate_hz must be in {WS_RATE_RANGE_HZ}")
            return
        rate = {"hz": rate_hz}

        async def reader():
            window, count = loop.time(), 0
            while True:
                msg = await ws.receive_text()
                count += 1
                if loop.time() - window >= 1.0:
                    window, count = loop.time(), 1
                if count > WS_MESSAGES_PER_S:  # a client flooding its socket: told, not obeyed
                    if count == WS_MESSAGES_PER_S + 1:
                        await ws.send_text(json.dumps({"error": f"at most {WS_MESSAGES_PER_S} messages per second"}))
                    continue
                try:
                    hz = float(json.loads(msg).get("rate_hz"))
                    if WS_RATE_RANGE_HZ[0] <= hz <= WS_RATE_RANGE_HZ[1]:
                        rate["hz"] = hz
                        continue
                    err = f"rate_hz must be in {WS_RATE_RANGE_HZ}"
                except (ValueError, TypeError, AttributeError):
                    err = 'send {"rate_hz": <number>}'
                await ws.send_text(json.dumps({"error": err}))

        loop = asyncio.get_running_loop()
        task = asyncio.create_task(reader())
        last = None
        next_send = loop.time()
        try:
            while not task.done():
                raw = bridge.state_raw()
                if raw is not None and raw is not last:
                    await ws.send_text(raw.decode())
                    last = raw
                # Deadline pacing: the rate holds whatever the send took.
                next_send = max(next_send + 1.0 / rate["hz"], loop.time() - 0.5)
                await asyncio.sleep(max(0.0, next_send - loop.time()))
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            task.cancel()

    class GainsAccepted(BaseModel):
        accepted: bool = True
        gains: dict

    def _gains(payload: dict) -> GainsAccepted:
        require_online()
        answer = bridge.ask(topics.gains, payload)
        if answer is None:
            raise HTTPException(503, "twin offline: no answer to the gains request")
        if not answer.get("accepted"):
            raise Unprocessable(["body"], str(answer.get("error")), "unstable_gains")
        return GainsAccepted(gains=answer["gains"])

    @app.post("/api/gains", response_model=GainsAccepted, tags=["gains"], dependencies=driving, responses=_WRITE)
    def gains(cmd: GainsCommand) -> GainsAccepted:
        """Tune live: any of `locomotion_poles` [l1, l2], `k_dob`, `k_vef`, `standstill_pole`, `envelope_margin`.
        Refused (422, naming the speed and the eigenvalue) unless the closed loop of Eq. (state_eq_run)
        with the VEF loop is stable at every speed in 0-2.2 m/s; accepted gains ramp in over 1 s."""
        return _gains(cmd.changes())

    @app.post("/api/gains/reset", response_model=GainsAccepted, tags=["gains"], dependencies=driving, responses=_WRITE)
    def gains_reset(cmd: EmptyCommand) -> GainsAccepted:
        """Back to the configured gains (body `{}`)."""
        return _gains({"reset": True})

    class HistorySpan(BaseModel):
        t_from: float = Field(description="oldest simulated time held, s")
        t_to: float = Field(description="newest, s")

    class HistoryWindow(HistorySpan):
        rate_hz: float = Field(description="the rate delivered (lowered for long windows)")
        states: list[dict]

    def _window(t_from: Optional[float], t_to: Optional[float], rate_hz: float) -> tuple[float, float, float]:
        """The requested window within what is held, and the rate that keeps it under HISTORY_MAX_STATES."""
        span = bridge.history.span()
        if span is None:
            raise HTTPException(503, "no history yet: no state from the twin")
        a = span[0] if t_from is None else max(span[0], t_from)
        b = span[1] if t_to is None else min(span[1], t_to)
        if b > a and (b - a) * rate_hz > HISTORY_MAX_STATES:
            rate_hz = HISTORY_MAX_STATES / (b - a)  # a long window comes downsampled, never refused
        return a, b, rate_hz

    @app.get("/api/history/span", response_model=HistorySpan, tags=["history"], dependencies=guarded,
             responses={**_GUARD, **_doc(503, "no history yet")})
    def history_span() -> HistorySpan:
        """The simulated times the API server holds (the last 10 minutes of this run, at 100 Hz)."""
        span = bridge.history.span()
        if span is None:
            raise HTTPException(503, "no history yet: no state from the twin")
        return HistorySpan(t_from=span[0], t_to=span[1])

    @app.get("/api/history", response_model=HistoryWindow, tags=["history"], dependencies=guarded,
             responses={**_GUARD, **_doc(422, "a window or rate out of range", ValidationFailed), **_doc(503, "no history yet")})
    def history(t_from: Optional[float] = Query(None, allow_inf_nan=False, description="s, simulated (default: the oldest held)"),
                t_to: Optional[float] = Query(None, allow_inf_nan=False, description="s, simulated (default: the newest)"),
                rate_hz: float = Query(10.0, gt=0.0, le=100.0, description="states per simulated second")) -> HistoryWindow:
        """The states of a window of the last 10 minutes (what the dashboard's timeline shows), within
        what is held; a long window comes downsampled to at most 20000 states."""
        a, b, rate = _window(t_from, t_to, rate_hz)
        return HistoryWindow(t_from=a, t_to=b, rate_hz=rate, states=bridge.history.window(a, b, rate) if b >= a else [])

    TRAIL_S, TRAIL_HZ = 20.0, 5.0  # the 3D view's trail: the last 20 s at 5 Hz, as live

    @app.post("/api/view/seek", response_model=Accepted, tags=["history"], dependencies=guarded,
              responses={**_WRITE, **_doc(409, "that moment is not in the history held")})
    def view_seek(cmd: ViewSeek) -> Accepted:
        """Show the 3D view at a moment of the history (the dashboard's timeline): the robot's pose,
        limbs and wheels then, and its trail up to then. POST /api/view/live returns it to live."""
        span = bridge.history.span()
        if span is None or not span[0] <= cmd.t <= span[1]:
            raise HTTPException(409, f"t = {cmd.t:g} s is not in the history held"
                                     + ("" if span is None else f" ({span[0]:.2f}-{span[1]:.2f} s)"))
        states = bridge.history.window(max(span[0], cmd.t - TRAIL_S), cmd.t, TRAIL_HZ)
        payload = {"schema": 1, "mode": "history", "t": cmd.t, "state": states[-1],
                   "trail": [s["base"]["pos_m"][:2] for s in states]}
        require_online()
        bridge.put(topics.view_seek, payload)
        return Accepted(topic=topics.view_seek, command={"mode": "history", "t": cmd.t})

    @app.post("/api/view/live", response_model=Accepted, tags=["history"], dependencies=guarded, responses=_WRITE)
    def view_live(cmd: EmptyCommand) -> Accepted:
        """The 3D view back to the live robot (body `{}`)."""
        payload = {"schema": 1, "mode": "live"}
        require_online()
        bridge.put(topics.view_seek, payload)
        return Accepted(topic=topics.view_seek, command=payload)

    @app.post("/api/replay/seek", response_model=Accepted, tags=["history"], dependencies=driving, responses=_COMMAND)
    def replay_seek(cmd: ReplaySeek) -> Accepted:
        """With twin-replay playing a recording: play on from simulated time t (the dashboard's
        "Play from here"). Refused when the state is not a replay."""
        state = require_online()
        if not state.get("replay"):
            raise HTTPException(409, "not a replay: the twin is live (twin-replay plays recordings)")
        return _send(topics.cmd_replay, {"seek_t": cmd.t})

    @app.get("/api/history.mcap", tags=["history"], dependencies=guarded, response_class=Response,
             responses={200: {"content": {"application/octet-stream": {}}, "description": "an MCAP file"},
                        **_GUARD, **_doc(422, "a window or rate out of range", ValidationFailed), **_doc(503, "no history yet")})
    def history_mcap(t_from: Optional[float] = Query(None, allow_inf_nan=False), t_to: Optional[float] = Query(None, allow_inf_nan=False),
                     rate_hz: float = Query(100.0, gt=0.0, le=100.0)) -> Response:
        """A window of the history as an MCAP file (the dashboard's "Download this window")."""
        a, b, rate = _window(t_from, t_to, rate_hz)
        body = window_mcap(bridge.history.window(a, b, rate, raw=True) if b >= a else [], topics)
        name = f"koraidon-window-{a:.1f}-{b:.1f}.mcap"
        return Response(body, media_type="application/octet-stream", headers={"content-disposition": f'attachment; filename="{name}"'})

    recorder = Recorder(lambda: bridge.session, topics, record_dir or DEFAULT_RECORD_DIR)

    class RecordStatus(BaseModel):
        recording: bool
        file: Optional[str]
        bytes: int
        files: list[str]
        messages: int
        directory: str

    @app.post("/api/record/start", response_model=RecordStatus, tags=["record"], dependencies=guarded, responses=_WRITE)
    def record_start(cmd: EmptyCommand) -> RecordStatus:
        """Record to MCAP in the service's --record directory (default ./recordings): state, commands, events, model."""
        require_online()
        return RecordStatus(**recorder.start())

    @app.post("/api/record/stop", response_model=RecordStatus, tags=["record"], dependencies=guarded, responses=_WRITE)
    def record_stop(cmd: EmptyCommand) -> RecordStatus:
        """Stop; the file gets the run's input trace (re-simulate it with `twin-scenario replay FILE.mcap`)."""
        return RecordStatus(**recorder.stop())

    @app.get("/api/record", response_model=RecordStatus, tags=["record"], dependencies=guarded, responses=_GUARD)
    def record_status() -> RecordStatus:
        return RecordStatus(**recorder.status())

    if record_now:
        @app.on_event("startup")
        def _record_from_the_start() -> None:
            def later():  # the twin may still be starting
                for _ in range(300):
                    if bridge.online():
                        recorder.start()
                        return
                    time.sleep(0.1)
            threading.Thread(target=later, daemon=True).start()

    @app.on_event("shutdown")
    def _finish_recording() -> None:
        recorder.close()

    if STATIC_DIR.is_dir():
        app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")

        @app.get("/", include_in_schema=False)
        def index(request: Request):
            query = request.url.query  # keep e.g. ?view=0 (a ?token= is taken and removed by the page)
            return RedirectResponse("/static/index.html" + (f"?{query}" if query else ""))

    return app
