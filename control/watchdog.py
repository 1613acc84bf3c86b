"""The dead-man's handle on rider and remote commands (ours): a policy any service uses,
the twin's or a real robot's, so that a dead client can never leave the robot driving.

A command that asks for anything (throttle, steer, lean, P1yd) must be refreshed within
`timeout_s` of wall time, or its source expires: the service sets it to neutral and says so.
A rider's robot that was moving is then braked: the grip is pushed at `brake_grip` until V_ox
is under `stopped_mps` (the remote's speed request of 0 brakes by itself). Wall time, also when
the simulation runs faster than real time: the handle detects a dead client, and a client's
silence is wall time.
"""

from __future__ import annotations

WATCHDOG_S = 0.5
BRAKE_GRIP = -0.5
STOPPED_MPS = 0.05
SOURCES = ("rider", "remote")


class DeadMan:
    def __init__(self, timeout_s: float = WATCHDOG_S, brake_grip: float = BRAKE_GRIP, stopped_mps: float = STOPPED_MPS) -> None:
        self.timeout_s, self.brake_grip, self.stopped_mps = timeout_s, brake_grip, stopped_mps
        self.reset()

    def reset(self) -> None:
        self.last = {s: None for s in SOURCES}  # wall time of the last non-neutral command
        self.braking = False  # the rider's robot is being braked to a stop

    def heard(self, source: str, active: bool, now_s: float) -> None:
        """A command from `source` arrived at `now_s`; `active`: it asks for something."""
        self.last[source] = now_s if active else None
        if source == "rider":
            self.braking = False  # the rider is back in charge

    def expired(self, now_s: float, rider_present: bool) -> list[str]:
        """The sources silent for more than timeout_s (each reported once); a rider's starts the brake."""
        out = []
        for source, last in self.last.items():
            if last is not None and now_s - last > self.timeout_s:
                self.last[source] = None
                out.append(source)
                if source == "rider" and rider_present:
                    self.braking = True
        return out

    def rider_grip(self, v_ox_mps: float, rider_present: bool) -> float | None:
        """The grip the brake asks for this tick (None when not braking); ends once stopped."""
        if not self.braking or not rider_present:
            self.braking = False
            return None
        moving = v_ox_mps > self.stopped_mps
        if not moving:
            self.braking = False
        return self.brake_grip if moving else 0.0
