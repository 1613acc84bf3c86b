"""Draw docs/architecture.png: the processes and the Zenoh topics between them."""

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

OUT = Path(__file__).resolve().parent / "architecture.png"


def box(ax, x, y, w, h, title, lines, colour):
    ax.add_patch(FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.02", fc=colour, ec="#333", lw=1.2))
    ax.text(x + w / 2, y + h - 0.06, title, ha="center", va="top", fontsize=11, weight="bold")
    for i, line in enumerate(lines):
        ax.text(x + 0.08, y + h - 0.36 - 0.2 * i, line, ha="left", va="top", fontsize=8.2, family="monospace")


def arrow(ax, a, b, label, colour="#333", rad=0.0, dy=0.0):
    ax.add_patch(FancyArrowPatch(a, b, arrowstyle="-|>", mutation_scale=13, lw=1.3, color=colour,
                                 connectionstyle=f"arc3,rad={rad}"))
    ax.text((a[0] + b[0]) / 2, (a[1] + b[1]) / 2 + dy, label, ha="center", va="center", fontsize=7.8,
            color=colour, bbox=dict(fc="white", ec="none", alpha=0.85, pad=1))


fig, ax = plt.subplots(figsize=(12, 7.6))
ax.set_xlim(0, 12)
ax.set_ylim(0, 7.3)
ax.axis("off")
ax.set_title("Koraidon twin: processes (started by `make run` = python -m server) and Zenoh topics, all on 127.0.0.1", fontsize=11)
ax.set_ylim(0, 7.3)

box(ax, 0.3, 4.1, 3.8, 2.7, "twin  (python -m twin)", [
    "Twin: MuJoCo physics at 1 kHz (or plant)", "control/: balance 500 Hz,", "  limbs and neck 200 Hz (numpy)",
    "sensor layer: noise, bias, latency", "paced to wall time (--speed)", "Zenoh router tcp/127.0.0.1:7447",
    "dead-man 0.5 s (control/watchdog.py)", "input trace; latest command per tick",
    "queryables: model, schema, gains, trace"], "#fde2dc")
box(ax, 7.9, 4.1, 3.8, 2.7, "api  (python -m server.api)", [
    "FastAPI + uvicorn", "http://127.0.0.1:8000  (/docs)", "GET  /api/health /api/state",
    "POST /api/rider /api/remote /api/gains", "POST /api/sim/*  /api/record/*",
    "GET  /api/history (10 min), /api/schema", "WS   /ws/state (1-100 Hz)",
    "guard: Host, Origin, JSON, 64 KiB, 429", "recorder -> MCAP; --foxglove :8765"], "#dcebfd")
box(ax, 7.9, 0.3, 3.8, 2.3, "viewer  (-m web_panels.viewer)", [
    "viser 3D view, up to 60 Hz", "http://127.0.0.1:8080 (get_port())", "geometry: koraidon/model",
    "numpy kinematics from the state", "gait dials, roll bar, CoM, trail",
    "watch only; Host + Origin guard"], "#e2f5dc")
box(ax, 0.3, 0.3, 3.8, 2.3, "launcher  (python -m server)", [
    "starts twin, api, viewer", "restarts a dead child with backoff", "  and an event on koraidon/events",
    "replaces a twin silent for 2 s", "children die with it (PDEATHSIG)",
    "token: to the children by environment"], "#eeeeee")
box(ax, 4.55, 0.3, 2.9, 1.3, "browser", ["dashboard :8000/", "iframe: 3D view :8080"], "#fff6d6")
box(ax, 4.35, 1.8, 2.2, 0.95, "twin-replay FILE", ["the router instead of", "the twin: 'replay'"], "#f3e5f5")

arrow(ax, (4.1, 6.35), (7.9, 6.35), "koraidon/state  (100 Hz JSON)", "#b03a2e", dy=0.14)
arrow(ax, (4.1, 5.85), (7.9, 5.85), "koraidon/events", "#b03a2e", dy=0.14)
arrow(ax, (7.9, 5.3), (4.1, 5.3), "koraidon/cmd/rider | remote | sim | gains", "#1f5fa8", dy=0.14)
arrow(ax, (4.1, 4.95), (7.9, 4.95), "koraidon/accepted (command, tick, source)", "#b03a2e", dy=0.14)
arrow(ax, (7.9, 4.55), (4.1, 4.55), "get model | schema | gains | trace; alive/twin", "#555", dy=0.14)
arrow(ax, (4.1, 4.2), (7.9, 2.35), "state, model, alive/twin", "#b03a2e", dy=0.2)
arrow(ax, (10.6, 2.6), (10.6, 4.1), "alive/viewer,\nviewer/info (URL)", "#555")
arrow(ax, (6.9, 1.6), (8.6, 4.1), "REST 20 Hz + WebSocket", "#1f5fa8", dy=0.0)
arrow(ax, (7.45, 0.8), (7.9, 0.8), "", "#2e7d32")
ax.text(7.7, 0.55, "viser ws", fontsize=7.5, color="#2e7d32", ha="center")
arrow(ax, (3.75, 2.6), (3.75, 4.1), "spawns,\nwatches", "#666")
box(ax, 0.3, 2.8, 2.75, 0.85, "plant (--plant process)", ["python -m twin.plant: MuJoCo,", "sensor layer; lock-step"], "#fbeee6")
arrow(ax, (0.75, 3.65), (0.75, 4.1), "", "#8e44ad")
arrow(ax, (1.35, 4.1), (1.35, 3.65), "", "#8e44ad")
ax.text(1.5, 3.88, "robot/sensors (up), robot/commands,\nsim/plant (down): docs/ROBOT_INTERFACE.md", fontsize=6.8, color="#8e44ad",
        va="center", ha="left", bbox=dict(fc="white", ec="none", alpha=0.85, pad=1))
ax.text(6.0, 7.0, "Zenoh: twin = router listening on loopback; api, viewer, launcher = clients; multicast and gossip scouting off.",
        ha="center", fontsize=8.5, style="italic")
fig.savefig(OUT, dpi=110, bbox_inches="tight")
print(OUT)
