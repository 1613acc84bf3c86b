"""`twin-replay FILE [--speed X] [--start T]`: publish a recording on the twin's Zenoh keys.

The 3D view and the dashboard show it as if it were live (each state carries `"replay": true`,
and they say so); no twin process is needed: this process is the Zenoh router, holds the twin's
liveliness token and answers the model and schema queries from the recording. States go out
paced by their simulated time (`--speed` x), from `--start` seconds into the recording;
`koraidon/cmd/sim` pause and resume work as on the twin, and `koraidon/cmd/replay` {"seek_t": t}
(the dashboard's "Play the recording from here") plays on from t. It exits at the end of the file.
"""

from __future__ import annotations

import argparse
import bisect
import json
import signal
import sys
import threading
import time

import zenoh
from mcap.reader import make_reader

from twin.bus import DEFAULT_ENDPOINT, DEFAULT_PREFIX, Topics, encode, zenoh_config


def load(path: str) -> tuple[list, list, bytes | None]:
    """A recording's states as (t, bytes, log_time), its events as (log_time, bytes), and its model payload."""
    states, events, model = [], [], None
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            topic = channel.topic
            if topic.endswith("/state"):
                states.append((json.loads(message.data)["t"], message.data, message.log_time))
            elif topic.endswith("/events"):
                events.append((message.log_time, message.data))
            elif topic.endswith("/model"):
                model = message.data
    return states, events, model


def _seek_index(times: list, t: float, now: int) -> int:
    """The state to play on from for simulated time t: a recording's time runs back at each reset, so
    of the states at t the latest played so far (what the dashboard's timeline showed), else the
    first one after; none at t: the nearest."""
    near = [k for k, tk in enumerate(times) if abs(tk - t) <= 0.006]
    if not near:
        return min(range(len(times)), key=lambda k: abs(times[k] - t))
    before = [k for k in near if k <= now]
    return before[-1] if before else near[0]


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="twin-replay", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("file", help="a recording (koraidon-*.mcap)")
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (0.05-100)")
    p.add_argument("--start", type=float, default=0.0, help="seconds into the recording to start from")
    p.add_argument("--endpoint", default=DEFAULT_ENDPOINT)
    p.add_argument("--prefix", default=DEFAULT_PREFIX)
    args = p.parse_args(argv)
    if not 0.05 <= args.speed <= 100.0:
        p.error("--speed must be in [0.05, 100]")
    try:
        states, events, model = load(args.file)
    except (OSError, ValueError, KeyError) as exc:
        print(f"twin-replay: cannot read {args.file}: {exc}", file=sys.stderr)
        return 2
    if not states:
        print(f"twin-replay: {args.file} has no states", file=sys.stderr)
        return 2
    topics = Topics(args.prefix)
    session = zenoh.open(zenoh_config(listen=[args.endpoint]))
    pub = session.declare_publisher(topics.state)
    pub_events = session.declare_publisher(topics.events)
    token = session.liveliness().declare_token(topics.alive_twin)
    handles = [token]
    if model is not None:
        handles.append(session.declare_queryable(topics.model, lambda q: q.reply(topics.model, model)))
    paused = threading.Event()

    def on_sim(sample) -> None:
        try:
            action = json.loads(sample.payload.to_bytes()).get("action")
        except (ValueError, AttributeError):
            return
        if action == "pause":
            paused.set()
        elif action == "resume":
            paused.clear()

    handles.append(session.declare_subscriber(topics.cmd_sim, on_sim))
    seek: list = []  # the dashboard's "Play the recording from here" (POST /api/replay/seek)

    def on_seek(sample) -> None:
        try:
            t = float(json.loads(sample.payload.to_bytes())["seek_t"])
        except (ValueError, TypeError, KeyError):
            return
        if t == t and abs(t) < 1e9:  # finite
            seek.append(t)

    handles.append(session.declare_subscriber(topics.cmd_replay, on_seek))
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    t_first = states[0][0]
    todo = [s for s in states if s[0] >= t_first + args.start]
    print(f"twin-replay: {len(todo)} states of {args.file} from t = {t_first + args.start:.2f} s at {args.speed:g}x "
          f"on {args.endpoint}", flush=True)
    pub_events.put(encode({"schema": 1, "type": "replay_started", "file": args.file, "wall_time": time.time()}))
    wall0, sim0 = time.monotonic(), todo[0][0] if todo else t_first
    events = sorted(events)
    times = [x[0] for x in states]
    i, j = (states.index(todo[0]) if todo else len(states)), 0  # the next state and the next event
    while i < len(states) and not stop.is_set():
        if seek:  # play on from there: the next state at or after seek_t, the events from then
            i = _seek_index(times, seek.pop(), i)
            j = bisect.bisect_left([e[0] for e in events], states[i][2])
            wall0, sim0 = time.monotonic(), states[i][0]
            pub_events.put(encode({"schema": 1, "type": "replay_seek", "t": states[i][0], "wall_time": time.time()}))
        t, data, log_time = states[i]
        while paused.is_set() and not stop.is_set() and not seek:
            time.sleep(0.05)
            wall0, sim0 = time.monotonic(), t  # resume from here
        if stop.is_set():
            break
        if seek:
            continue
        delay = wall0 + (t - sim0) / args.speed - time.monotonic()
        if delay > 0:
            time.sleep(min(delay, 0.05))
            if delay > 0.05:
                continue  # not yet: look for a seek meanwhile
        state = json.loads(data)
        state["replay"] = True
        state["wall_time"] = time.time()  # the dashboard's state age: now, not when it was recorded
        pub.put(encode(state))
        while j < len(events) and events[j][0] <= log_time:
            pub_events.put(events[j][1])
            j += 1
        i += 1
    pub_events.put(encode({"schema": 1, "type": "replay_ended", "file": args.file, "wall_time": time.time()}))
    for h in handles:
        try:
            h.undeclare()
        except Exception:
            pass
    session.close()
    print("twin-replay: done", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
