"""The MuJoCo plant in its own process, reached only through robot-level Zenoh messages.

    python -m twin.plant --connect tcp/127.0.0.1:7447 --prefix koraidon --args '{"seed": 0}'

started by `ZenohBackend` (Twin(plant="process"), `make run ARGS="--plant process"`). The
controller process then holds exactly what would face the real robot: it publishes actuator
commands and reads sensors, nothing else (docs/ROBOT_INTERFACE.md).

Robot-level (what a real robot's driver would speak too):
- `{prefix}/robot/commands` (controller -> robot): {"seq", "commands": Commands | null,
  "steps", "measure"}: hold the commands for `steps` physics steps (1 kHz), then, if
  `measure`, sample the sensors;
- `{prefix}/robot/sensors` (robot -> controller): {"seq", "t", "sensors": Sensors | null}, one
  per commands message (the lock-step acknowledgement), with the sample when asked for.

Simulation-only, a queryable `{prefix}/sim/plant` (a real robot has none of it): "info",
"reset", "rider" (the rider's lean and hands), "push", "truth" (pose, joints, contacts and the
plant's events for the state), "close". The controller waits for every reply, so the order of
world inputs and commands is the in-process order: the same seed gives the same run.

Lock-step, not real time: the plant advances only when told, so a slow link or a busy machine
slows the run down but never changes it (tests/test_plant_process.py checks every state field
against the in-process twin). The service paces the loop to wall time as it does in process.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
import weakref

import zenoh

from control.controller import Commands, Sensors
from twin.actuators import ActuatorLimits
from twin.backend import MujocoBackend, commands_from_dict, commands_to_dict, sensors_from_dict, sensors_to_dict
from twin.bus import Topics, encode, zenoh_config
from twin.limits import finite_number
from twin.model.loader import load_model
from twin.model.table1 import table1
from twin.sensors import LIMB_AND_NECK_JOINTS, SensorConfig

log = logging.getLogger("twin.plant")
REPLY_TIMEOUT_S = 10.0  # a lock-step reply later than this means the plant is gone
STEPS_MAX = 10_000  # physics steps one commands message may ask for (10 s)


def plant_args_to_json(args: dict) -> str:
    out = dict(args)
    for key in ("sensors", "actuator_limits"):
        if dataclasses.is_dataclass(out.get(key)):
            out[key] = dataclasses.asdict(out[key])
    return json.dumps(out)


def plant_args_from_json(text: str) -> dict:
    args = json.loads(text)
    if args.get("sensors") is not None:
        args["sensors"] = SensorConfig(**args["sensors"])
    if args.get("actuator_limits") is not None:
        args["actuator_limits"] = ActuatorLimits(**args["actuator_limits"])
    return args


# -- the plant process -----------------------------------------------------------------------

class PlantServer:
    """A MujocoBackend served on the plant topics. Every message is checked; a bad one is logged and
    answered with an error, and changes nothing.

    Zenoh's callbacks only queue what arrives (they run on Zenoh's own threads: blocking or
    calling Zenoh there stalls the session); `serve()` handles it on the calling thread, in arrival order.
    """

    def __init__(self, session: zenoh.Session, backend: MujocoBackend, topics: Topics) -> None:
        self.backend, self.topics = backend, topics
        self.closed = threading.Event()
        self._inbox: queue.SimpleQueue = queue.SimpleQueue()
        self._pub = session.declare_publisher(topics.robot_sensors)
        self._truth_pub = session.declare_publisher(topics.sim_truth)
        self._sub = session.declare_subscriber(topics.robot_commands, lambda s: self._inbox.put(("commands", s.payload.to_bytes())))
        self._queryable = session.declare_queryable(topics.sim_plant, lambda q: self._inbox.put(("sim", q)))

    def serve(self, keep_going=lambda: True, poll_s: float = 0.25) -> None:
        """Handle messages until "close" or until keep_going() turns false (checked every poll_s)."""
        while not self.closed.is_set() and keep_going():
            try:
                kind, item = self._inbox.get(timeout=poll_s)
            except queue.Empty:
                continue
            if kind == "commands":
                self._pub.put(encode(self.handle_commands(item)))
            else:
                payload = item.payload.to_bytes() if item.payload is not None else b"{}"
                item.reply(self.topics.sim_plant, encode(self.handle_sim(payload)))
                del item  # the query is answered and finished

    def handle_commands(self, raw: bytes) -> dict:
        seq = None
        try:
            msg = json.loads(raw)
            if not isinstance(msg, dict):
                raise ValueError("a commands message must be an object")
            seq = msg.get("seq")
            if not isinstance(seq, int) or isinstance(seq, bool):
                seq = None
                raise ValueError("seq must be an integer")
            steps = msg.get("steps", 0)
            if not isinstance(steps, int) or isinstance(steps, bool) or not 0 <= steps <= STEPS_MAX:
                raise ValueError(f"steps must be an integer in [0, {STEPS_MAX}]")
            measure = msg.get("measure", False)
            if not isinstance(measure, bool):
                raise ValueError("measure must be a bool")
            truth = msg.get("truth", False)
            if not isinstance(truth, bool):
                raise ValueError("truth must be a bool")
            cmd_raw = msg.get("commands")
            cmd = None if cmd_raw is None else commands_from_dict(cmd_raw, self.backend.commanded_joints)
        except (ValueError, TypeError, UnicodeDecodeError) as exc:
            log.warning("commands refused: %s", exc)
            return {"seq": seq, "error": str(exc)}  # answered, so a sender never waits
        b = self.backend
        b.apply(cmd, steps=steps, measure_after=measure)
        s = b.measure() if measure else None
        if truth:  # the end of a twin step: what its state needs, on the simulation's own topic
            self._truth_pub.put(encode({"seq": seq, **self._truth()}))
        return {"seq": seq, "t": b.time_s, "sensors": None if s is None else sensors_to_dict(s)}

    def _truth(self) -> dict:
        b = self.backend
        return {"truth": b.truth(), "events": b.drain_events(), "diverged": b.diverged()}

    def handle_sim(self, raw: bytes) -> dict:
        try:
            msg = json.loads(raw)
            if not isinstance(msg, dict):
                raise ValueError("a sim request must be an object")
            return self._sim(msg)
        except (ValueError, TypeError, KeyError, UnicodeDecodeError) as exc:
            return {"ok": False, "error": str(exc)}

    def _sim(self, msg: dict) -> dict:
        b, op = self.backend, msg.get("op")
        if op == "info":
            return {"ok": True, "pid": os.getpid(), "timestep_s": float(b.model.opt.timestep)}
        if op == "reset":
            b.reset(finite_number(msg.get("standstill_sign", 1.0)))
        elif op == "rider":
            b.set_rider(*(finite_number(msg[k]) for k in ("lean_rad", "grip_steer", "grip_pull")))
        elif op == "push":
            force = msg["force_n"]
            if not isinstance(force, list) or len(force) != 3:
                raise ValueError("force_n must be a list of 3 numbers")
            b.push([finite_number(x) for x in force], finite_number(msg["until_s"]))
        elif op == "truth":
            return {"ok": True, **self._truth()}
        elif op == "close":
            self.closed.set()
        else:
            raise ValueError(f"unknown op {op!r}")
        return {"ok": True, "t": b.time_s}

    def close(self) -> None:
        for entity in (self._queryable, self._sub, self._pub, self._truth_pub):
            entity.undeclare()


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m twin.plant", description=__doc__.splitlines()[0])
    p.add_argument("--connect", required=True, help="the Zenoh router to connect to (loopback only)")
    p.add_argument("--prefix", default="koraidon")
    p.add_argument("--args", default="{}", help="MujocoBackend's arguments as JSON")
    a = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s plant %(levelname)s %(message)s")
    backend = MujocoBackend(**plant_args_from_json(a.args))
    parent = os.getppid()
    session = zenoh.open(zenoh_config(connect=[a.connect]))
    server = PlantServer(session, backend, Topics(a.prefix))
    log.info("plant up (pid %d) on %s under %s/", os.getpid(), a.connect, a.prefix)
    signal.signal(signal.SIGTERM, lambda *_: server.closed.set())
    try:
        # Leave with the controller: on "close", SIGTERM, or when the process that started us is gone.
        server.serve(keep_going=lambda: os.getppid() == parent)
    finally:
        server.close()
        session.close()
    return 0


# -- the controller's side -------------------------------------------------------------------

def _free_loopback_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_process(proc: subprocess.Popen) -> None:
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(3.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(3.0)


class PlantGone(RuntimeError):
    """The plant process stopped answering."""


class ZenohBackend:
    """The Backend of twin/backend.py over the plant topics, with the plant in a child process.

    Args:
        plant_args: MujocoBackend's arguments (the plant's; the controller never sees them).
        session, endpoint: a Zenoh session to use and the router endpoint the plant should connect
            to (the service's). Without them: a private router on a free loopback port.
    """

    def __init__(self, plant_args: dict, session: zenoh.Session | None = None, endpoint: str | None = None,
                 prefix: str = "koraidon") -> None:
        self.topics = Topics(prefix)
        self.rider_present = bool(plant_args.get("rider", True))
        # The robot's description, loaded here as a real robot's would be: for the 3D view and the state.
        self.model = load_model(rider=self.rider_present, rider_mass_kg=plant_args.get("rider_mass_kg", 70.0),
                                terrain=plant_args.get("terrain", "flat"),
                                cog_height_offset_m=plant_args.get("cog_height_offset_m", 0.0),
                                inertia_scale=plant_args.get("inertia_scale", 1.0),
                                terrain_angle_rad=plant_args.get("terrain_angle_rad"))
        self.table1 = table1(self.model)
        self.rear_wheel_dof = int(self.model.joint("rear_wheel").dofadr[0])
        self.act = {self.model.actuator(i).name: i for i in range(self.model.nu)}
        self._own_session = session is None
        self._closed = False
        if session is None:
            endpoint = f"tcp/127.0.0.1:{_free_loopback_port()}"
            session = zenoh.open(zenoh_config(listen=[endpoint]))
        elif endpoint is None:
            raise ValueError("a shared session needs the endpoint its router listens on")
        self.session, self.endpoint = session, endpoint
        self._replies: queue.Queue = queue.Queue()
        self._sub = session.declare_subscriber(self.topics.robot_sensors, lambda s: self._replies.put(s.payload.to_bytes()))
        self._truths: queue.Queue = queue.Queue()
        self._truth_sub = session.declare_subscriber(self.topics.sim_truth, lambda s: self._truths.put(s.payload.to_bytes()))
        self._pub = session.declare_publisher(self.topics.robot_commands)
        self._seq = 0
        self._sample: Sensors | None = None
        self._truth: dict | None = None
        self._events: list = []
        self._diverged = False
        self.time_s = 0.0
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "twin.plant", "--connect", endpoint, "--prefix", prefix, "--args", plant_args_to_json(plant_args)],
            stdin=subprocess.DEVNULL,
        )
        self._finalizer = weakref.finalize(self, _stop_process, self.proc)
        self._wait_for_plant()

    def _wait_for_plant(self, timeout_s: float = 60.0) -> None:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise PlantGone(f"the plant process exited with {self.proc.returncode} while starting")
            try:
                info = self._sim({"op": "info"}, timeout_s=0.5)
                self.plant_pid = info["pid"]
                return
            except PlantGone:
                time.sleep(0.1)
        raise PlantGone(f"the plant process did not answer within {timeout_s} s")

    def _sim(self, msg: dict, timeout_s: float = REPLY_TIMEOUT_S) -> dict:
        if self.proc.poll() is not None:
            raise PlantGone(f"the plant process exited with {self.proc.returncode}")
        for reply in self.session.get(self.topics.sim_plant, payload=encode(msg), timeout=timeout_s):
            if reply.ok is None:
                continue
            out = json.loads(reply.ok.payload.to_bytes())
            if not out.get("ok"):
                raise ValueError(f"the plant refused {msg.get('op')!r}: {out.get('error')}")
            return out
        if self.proc.poll() is not None:  # it died with the query in flight
            raise PlantGone(f"the plant process exited with {self.proc.returncode} (no answer to {msg.get('op')!r})")
        raise PlantGone(f"no answer from the plant to {msg.get('op')!r}")

    # -- the world -----------------------------------------------------------------------
    def reset(self, standstill_sign: float = 1.0) -> None:
        self._sim({"op": "reset", "standstill_sign": float(standstill_sign)})
        self._sample, self._truth, self._events, self._diverged, self.time_s = None, None, [], False, 0.0

    def set_rider(self, lean_rad: float, grip_steer: float, grip_pull: float) -> None:
        self._sim({"op": "rider", "lean_rad": lean_rad, "grip_steer": grip_steer, "grip_pull": grip_pull})

    def push(self, force_n, until_s: float) -> None:
        self._sim({"op": "push", "force_n": [float(x) for x in force_n], "until_s": float(until_s)})

    # -- the robot -----------------------------------------------------------------------
    def _exchange(self, commands: Commands | None, steps: int, measure: bool, truth: bool = False) -> Sensors | None:
        self._seq += 1
        self._pub.put(encode({"seq": self._seq, "commands": None if commands is None else commands_to_dict(commands),
                              "steps": int(steps), "measure": bool(measure), "truth": truth}))
        msg = self._answer(self._replies, "commands")
        self.time_s = float(msg["t"])
        self._truth = None
        if truth:
            out = self._answer(self._truths, "truth")
            self._truth, self._diverged = out["truth"], out["diverged"]
            self._events.extend(out["events"])
        raw_s = msg.get("sensors")
        return None if raw_s is None else sensors_from_dict(raw_s, LIMB_AND_NECK_JOINTS)

    def _answer(self, inbox: queue.Queue, what: str) -> dict:
        """The plant's message on inbox for the commands of this seq (others' answers are skipped)."""
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        while True:
            try:
                raw = inbox.get(timeout=0.1)
            except queue.Empty:
                if self.proc.poll() is not None:
                    raise PlantGone(f"the plant process exited with {self.proc.returncode} ({what} seq {self._seq})") from None
                if time.monotonic() > deadline:
                    raise PlantGone(f"the plant process is not answering ({what} seq {self._seq})") from None
                continue
            msg = json.loads(raw)
            if msg.get("seq") != self._seq:
                continue  # an answer to somebody else's message on the robot topic
            if msg.get("error"):
                raise ValueError(f"the plant refused the commands: {msg['error']}")
            return msg

    def measure(self) -> Sensors:
        if self._sample is not None:
            s, self._sample = self._sample, None
            return s
        return self._exchange(None, 0, True)

    def apply(self, commands: Commands | None, steps: int = 0, measure_after: bool = False) -> None:
        # Twin.step's last apply is the one that does not sample ahead: the truth for its state
        # comes back after it (koraidon/sim/truth), a round trip a step fewer than a truth query.
        self._sample = self._exchange(commands, steps, measure_after, truth=not measure_after)

    # -- truth, for the state --------------------------------------------------------------
    def _fetch_truth(self) -> dict:
        if self._truth is None:
            out = self._sim({"op": "truth"})
            self._truth, self._diverged = out["truth"], out["diverged"]
            self._events.extend(out["events"])
        return self._truth

    def truth(self) -> dict:
        return self._fetch_truth()

    def drain_events(self) -> list:
        self._fetch_truth()
        out, self._events = self._events, []
        return out

    def diverged(self) -> bool:
        self._fetch_truth()
        return self._diverged

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        if self.proc.poll() is None:
            try:
                self._sim({"op": "close"}, timeout_s=2.0)
            except (PlantGone, ValueError):
                pass
            try:
                self.proc.wait(5.0)
            except subprocess.TimeoutExpired:
                pass
        self._finalizer()
        self._sub.undeclare()
        self._truth_sub.undeclare()
        self._pub.undeclare()
        if self._own_session:
            self.session.close()


if __name__ == "__main__":
    sys.exit(main())
