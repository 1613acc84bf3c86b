"""The balance mode state machine (paper Sec. IV and Fig. control_mode; the figure is missing).

    standstill --(motion requested)--> transition(start) --(V_ox and |delta_r| in range)--> locomotion
    transition (either direction) --(V_ox >= 0.2 m/s, |delta_r| <= 0.9 rad: the locomotion clamp)--> locomotion
    locomotion --(no drive, V_ox low)--> transition(stop) --(|delta_r| = pi/2)--> standstill
    locomotion --(drive, but V_ox < 0.08 m/s: stalled)--> transition(start), or (stop) until upright and still
    transition(stop) --(motion requested, upright and still)--> transition(start)
    transition(start) --(past twice the wait's bounds while |delta_r| > 0.6 rad)--> transition(stop)
    standstill <--(support requested / released)--> support
    any --(|phi_b| >= 0.25 rad, or past the outriggers and still rolling over)--> fallen (until reset)

- standstill: delta_r = +-pi/2, the DCM law of Eq. (u_DCM) through the drive torque.
- transition: delta_r travels between +-pi/2 and the running range by
  rear-contact acceleration vectoring (control/transition.py): the wheel
  turns toward the direction it must push to keep balance while it starts or
  brakes; going to standstill it ends on whichever side of +-pi/2 it reaches.
- locomotion: delta_r from the steering-rate law of Eq. (u_run); the drive
  torque is the rider's plus the fore-aft perturbation.
- support: standstill balance with the limbs reaching the ground to help
  mounting and dismounting; motion requests are ignored.
- fallen (ours, issue 15): the robot is beyond the outriggers and no law of the
  paper can bring it back; drive off, steering neutral, limbs at rest. Only a
  reset leaves it. Resting on an outrigger (0.088 rad) is not a fall: there the
  balance laws keep working and bring the robot back upright where they can.

V_ox here is read from the rear wheel's speed as a wheel on the ground could have it
(control/estimation.py, ground_wheel_speed; ours): lifted on an outrigger, the wheel's own
speed flipped the mode at every tick.

The locomotion law is never active below `locomotion_on_speed_mps` or with
the rear wheel far from straight: its steering-rate command divides by
R_r omega_r cos(delta_r).
"""

from __future__ import annotations

import math

from control.config import ModeConfig

STANDSTILL, TRANSITION, LOCOMOTION, SUPPORT, FALLEN = "standstill", "transition", "locomotion", "support", "fallen"
MODES = (STANDSTILL, TRANSITION, LOCOMOTION, SUPPORT, FALLEN)
HALF_PI = 0.5 * math.pi


class ModeMachine:
    def __init__(self, config: ModeConfig, standstill_sign: float = 1.0) -> None:
        self.config = config
        self.mode = STANDSTILL
        self.direction = "none"  # "start" | "stop" while in transition
        self.standstill_sign = 1.0 if standstill_sign >= 0 else -1.0
        self.start_wait: str | None = None  # why a start asked for waits, in standstill or a stop ("feet", "spin", "lean")

    def locomotion_law_allowed(self, v_ox_mps: float, delta_r_rad: float) -> bool:
        """The guard of the locomotion law: rolling forward fast enough, rear wheel near straight."""
        c = self.config
        if v_ox_mps >= c.locomotion_on_fast_speed_mps and abs(delta_r_rad) <= c.locomotion_on_fast_steer_rad:
            return True  # rolling fast with the wheel still turned: only the steering law can hold the turn
        return v_ox_mps >= c.locomotion_on_speed_mps and abs(delta_r_rad) <= c.locomotion_on_steer_rad

    def has_fallen(self, roll_rad: float, roll_rate_rps: float, omega_rps: float) -> bool:
        """Fallen: |phi_b| past fallen_roll_rad, or past the outriggers with a roll 'capture point'
        phi_b + phi_b_dot/omega (the E2PMD-LIP's DCM in roll) beyond fallen_capture_roll_rad."""
        c = self.config
        if abs(roll_rad) >= c.fallen_roll_rad:
            return True
        capture = roll_rad + roll_rate_rps / omega_rps
        return abs(roll_rad) >= c.fallen_outrigger_rad and abs(capture) >= c.fallen_capture_roll_rad and capture * roll_rad > 0

    def update(
        self, wants_motion: bool, v_ox_mps: float, delta_r_rad: float, support_requested: bool = False, feet_down: bool = False,
        fallen: bool = False, upright: bool = True, still: bool = True, settled: bool = True,
    ) -> str:
        """Advance the machine. `feet_down`: the limbs are still (partly) on the ground after the
        support posture; no start until they are up, or the wheel would drive against their grip.
        `fallen`: has_fallen() of this tick; the fallen mode is left only by a reset.
        `upright`: the standstill DCM is near rest (ModeConfig.start_dcm_max_m); `still`: the yaw
        rate is below ModeConfig.start_yaw_rate_max_rps. A start waits for both, and `start_wait`
        says which it waits for (the state's `start_wait`, shown by the dashboard). `settled`:
        upright and still within the wider bounds of ModeConfig.start_abort_margin, which a start
        not yet turned must keep (start_waits_until_turned)."""
        c = self.config
        m = self.mode
        self.start_wait = None
        if m == FALLEN or fallen:
            m, self.direction = FALLEN, "none"
        elif m == STANDSTILL:
            if support_requested:
                m = SUPPORT
            elif wants_motion:
                self.start_wait = "feet" if feet_down else self._wait(upright, still)
                if self.start_wait is None:
                    m, self.direction = TRANSITION, "start"
        elif m == SUPPORT:
            if not support_requested:
                m = STANDSTILL
        elif m == TRANSITION and self.locomotion_law_allowed(v_ox_mps, delta_r_rad):
            # Rolling fast enough with the wheel near straight: the locomotion law takes over in
            # either direction of travel between the modes (its own stop path handles braking).
            m, self.direction = LOCOMOTION, "none"
        elif m == TRANSITION and self.direction == "start":
            if not wants_motion and v_ox_mps < c.locomotion_off_speed_mps:
                self.direction = "stop"
            elif c.start_waits_until_turned and abs(delta_r_rad) > c.locomotion_on_steer_rad and not settled:
                # Not yet turned, the start is not yet committed (ours): a lean or a
                # spin that comes while the wheel still points sideways sends it back to standstill
                # to wait, as a start from there does; swung on, the wheel crossed delta_r = 0 with no
                # lateral authority and the locomotion law got the body already thrown. Only past
                # twice the wait's bounds (`settled`): a start's own motion
                # crosses them for a tick.
                self.direction = "stop"
        elif m == TRANSITION and self.direction == "stop":
            # Going again before the stop has ended waits as a start from standstill does (ours);
            # a stop that reaches standstill while its start waits ends there all the same.
            self.start_wait = self._wait(upright, still) if wants_motion and c.restart_waits else None
            if wants_motion and self.start_wait is None:
                self.direction = "start"
            elif abs(delta_r_rad) >= HALF_PI - c.standstill_steer_tolerance_rad:
                m, self.direction = STANDSTILL, "none"
                self.standstill_sign = 1.0 if delta_r_rad >= 0 else -1.0
        elif m == LOCOMOTION:
            if not wants_motion and v_ox_mps < c.locomotion_off_speed_mps:
                m, self.direction = TRANSITION, "stop"
            elif v_ox_mps < c.locomotion_stall_speed_mps:
                # Stalled (or rolling backward) with the throttle on: the steering law has no
                # authority; the transition's torque law takes over until the robot rolls again.
                # Not upright or still spinning (often: on an outrigger, the lifted rear wheel
                # read as a stall), it is a stop (ours): the start waits as from standstill.
                m = TRANSITION
                ready = not c.restart_waits or self._wait(upright, still) is None
                self.direction = "start" if ready else "stop"
        self.mode = m
        return m

    @staticmethod
    def _wait(upright: bool, still: bool) -> str | None:
        return "spin" if not still else "lean" if not upright else None

    def standstill_goal(self, delta_r_rad: float) -> float:
        """delta_r to hold or reach: +-pi/2, on the side the wheel is on (or was held at)."""
        if self.mode == TRANSITION and self.direction == "stop":
            return HALF_PI if delta_r_rad >= 0 else -HALF_PI
        if self.mode == TRANSITION:
            return 0.0
        return self.standstill_sign * HALF_PI
