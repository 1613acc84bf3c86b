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

Over a batch (control/arrays.py) each robot has its own machine: modes, directions and waits are
indices (into MODES, DIRECTIONS, WAITS), ints for one robot or int arrays over N, and every
transition is a mask on the mode the robot was in.
"""

from __future__ import annotations

import math

from control.arrays import batch_namespace, namespace
from control.config import ModeConfig

MODES = ("standstill", "transition", "locomotion", "support", "fallen")  # the names the state shows
STANDSTILL, TRANSITION, LOCOMOTION, SUPPORT, FALLEN = range(5)
DIRECTIONS = ("none", "start", "stop")  # while in transition
NONE, START, STOP = range(3)
WAITS = (None, "feet", "spin", "lean")  # why a start asked for waits, in standstill or a stop
NO_WAIT, FEET, SPIN, LEAN = range(4)
HALF_PI = 0.5 * math.pi


class ModeMachine:
    def __init__(self, config: ModeConfig, standstill_sign=1.0, n: int | None = None) -> None:
        self.config = config
        xp = namespace(standstill_sign) if n is None else batch_namespace(n)
        self.mode = xp.full(n, STANDSTILL)
        self.direction = xp.full(n, NONE)
        self.standstill_sign = xp.where(standstill_sign >= 0, 1.0, -1.0) + xp.full(n, 0.0)
        self.start_wait = xp.full(n, NO_WAIT)

    def locomotion_law_allowed(self, v_ox_mps, delta_r_rad):
        """The guard of the locomotion law: rolling forward fast enough, rear wheel near straight.
        Rolling fast with the wheel still turned, only the steering law can hold the turn."""
        c = self.config
        fast = (v_ox_mps >= c.locomotion_on_fast_speed_mps) & (abs(delta_r_rad) <= c.locomotion_on_fast_steer_rad)
        return fast | ((v_ox_mps >= c.locomotion_on_speed_mps) & (abs(delta_r_rad) <= c.locomotion_on_steer_rad))

    def has_fallen(self, roll_rad, roll_rate_rps, omega_rps: float):
        """Fallen: |phi_b| past fallen_roll_rad, or past the outriggers with a roll 'capture point'
        phi_b + phi_b_dot/omega (the E2PMD-LIP's DCM in roll) beyond fallen_capture_roll_rad."""
        c = self.config
        capture = roll_rad + roll_rate_rps / omega_rps
        over = (abs(roll_rad) >= c.fallen_outrigger_rad) & (abs(capture) >= c.fallen_capture_roll_rad) & (capture * roll_rad > 0)
        return (abs(roll_rad) >= c.fallen_roll_rad) | over

    def update(self, wants_motion, v_ox_mps, delta_r_rad, support_requested=False, feet_down=False,
               fallen=False, upright=True, still=True, settled=True):
        """Advance the machine. `feet_down`: the limbs are still (partly) on the ground after the
        support posture; no start until they are up, or the wheel would drive against their grip.
        `fallen`: has_fallen() of this tick; the fallen mode is left only by a reset.
        `upright`: the standstill DCM is near rest (ModeConfig.start_dcm_max_m); `still`: the yaw
        rate is below ModeConfig.start_yaw_rate_max_rps. A start waits for both, and `start_wait`
        says which it waits for (the state's `start_wait`, shown by the dashboard). `settled`:
        upright and still within the wider bounds of ModeConfig.start_abort_margin, which a start
        not yet turned must keep (start_waits_until_turned). Each argument a bool or float for one
        robot, or an array over the batch; returns the mode."""
        c = self.config
        xp = namespace(self.mode, v_ox_mps, wants_motion)
        m0, d0, no = self.mode, self.direction, xp.logical_not
        fall = (m0 == FALLEN) | fallen
        alive = no(fall)
        m, d = xp.where(fall, FALLEN, m0), xp.where(fall, NONE, d0)
        start_wait = m0 * 0 + NO_WAIT
        wait = self._wait(xp, upright, still)
        slow = v_ox_mps < c.locomotion_off_speed_mps
        # The branches, each on the mode the robot was in (each only where some robot is in it).
        standing = alive & (m0 == STANDSTILL)
        if xp.any(standing):  # support, or a start once nothing waits
            asked = standing & no(support_requested) & wants_motion
            start_wait = xp.where(asked, xp.where(feet_down, FEET, wait), start_wait)
            go = asked & (start_wait == NO_WAIT)
            m = xp.where(standing & support_requested, SUPPORT, xp.where(go, TRANSITION, m))
            d = xp.where(go, START, d)
        supported = alive & (m0 == SUPPORT)
        if xp.any(supported):
            m = xp.where(supported & no(support_requested), STANDSTILL, m)
        moving = alive & (m0 == TRANSITION)
        if xp.any(moving):
            allowed = self.locomotion_law_allowed(v_ox_mps, delta_r_rad)
            # Rolling fast enough with the wheel near straight: the locomotion law takes over in
            # either direction of travel between the modes (its own stop path handles braking).
            handed = moving & allowed
            starting = moving & no(allowed) & (d0 == START)
            stopping = moving & no(allowed) & (d0 == STOP)
            # A start: given up when the throttle is off at a crawl, or (ours) while not yet turned: a
            # lean or a spin that comes while the wheel still points sideways sends it back to standstill
            # to wait, as a start from there does; swung on, the wheel crossed delta_r = 0 with no lateral
            # authority and the locomotion law got the body already thrown. Only past twice the wait's
            # bounds (`settled`): a start's own motion crosses them for a tick.
            untuned = (c.start_waits_until_turned & (abs(delta_r_rad) > c.locomotion_on_steer_rad)) & no(settled)
            abort = starting & ((no(wants_motion) & slow) | untuned)
            # A stop: going again before it has ended waits as a start from standstill does (ours); a
            # stop that reaches standstill while its start waits ends there all the same.
            stop_wait = xp.where(stopping & wants_motion & c.restart_waits, wait, NO_WAIT)
            start_wait = xp.where(stopping, stop_wait, start_wait)
            again = stopping & wants_motion & (stop_wait == NO_WAIT)
            landed = stopping & no(again) & (abs(delta_r_rad) >= HALF_PI - c.standstill_steer_tolerance_rad)
            m = xp.where(handed, LOCOMOTION, xp.where(landed, STANDSTILL, m))
            d = xp.where(handed | landed, NONE, xp.where(again, START, xp.where(abort, STOP, d)))
            self.standstill_sign = xp.where(landed, xp.where(delta_r_rad >= 0, 1.0, -1.0), self.standstill_sign)
        running = alive & (m0 == LOCOMOTION)
        if xp.any(running):
            # A stop when the drive is off at a crawl; stalled (or rolling backward) with the throttle
            # on, the steering law has no authority and the transition's torque law takes over until
            # the robot rolls again. Not upright or still spinning (often: on an outrigger, the lifted
            # rear wheel read as a stall), it is a stop (ours): the start waits as from standstill.
            braked = running & no(wants_motion) & slow
            stalled = running & no(braked) & (v_ox_mps < c.locomotion_stall_speed_mps)
            ready = (not c.restart_waits) | (wait == NO_WAIT)
            m = xp.where(braked | stalled, TRANSITION, m)
            d = xp.where(braked, STOP, xp.where(stalled, xp.where(ready, START, STOP), d))
        self.mode, self.direction, self.start_wait = m, d, start_wait
        return m

    @staticmethod
    def _wait(xp, upright, still):
        return xp.where(xp.logical_not(still), SPIN, xp.where(xp.logical_not(upright), LEAN, NO_WAIT))

    def standstill_goal(self, delta_r_rad):
        """delta_r to hold or reach: +-pi/2, on the side the wheel is on (or was held at)."""
        xp = namespace(self.mode, delta_r_rad)
        moving = self.mode == TRANSITION
        stop_side = xp.where(delta_r_rad >= 0, HALF_PI, -HALF_PI)
        return xp.where(moving & (self.direction == STOP), stop_side, xp.where(moving, 0.0, self.standstill_sign * HALF_PI))
