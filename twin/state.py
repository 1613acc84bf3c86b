"""The state dict: what the twin publishes (its typed contract and JSON Schema: twin/contract.py) (Zenoh `koraidon/state`) and returns.

Plain JSON types only. Units are in the names (rad, rad/s, m, m/s, N m).
Signs: x forward, y left, z up; roll phi_b positive about +x (the top moves
toward -y); yaw positive to the left; delta_f, delta_r positive to the left;
omega_r positive rolling forward; tau_drive positive drives forward along the
rear wheel's heading. Physical quantities are the simulator's truth; the
controller's own values (v_ox_est_mps, p1y_m, v_by_mps, v_byd_mps, v_ry_mps, p1yd_m,
theta_cpg_rad, limb phases) are what the controller computed from its sensors.
"""

from __future__ import annotations

from twin.contract import STATE_SCHEMA_VERSION  # the typed contract this dict follows



def build_state(tw) -> dict:
    t = tw.controller.telemetry()
    truth = tw.truth()
    joints = truth["joints"]
    omega_r = truth["omega_r_rps"]
    env = tw.controller.protection_status
    return {
        "schema": STATE_SCHEMA_VERSION,
        "t": truth["t"],
        "seq": int(tw.seq),
        "mode": t["mode"],
        "start_wait": t["start_wait"],
        "gait": t["gait"],
        "roll_rad": truth["roll_rad"],
        "roll_est_rad": t["roll_est_rad"],
        "pitch_rad": truth["pitch_rad"],
        "yaw_rad": truth["yaw_rad"],
        "yaw_rate_rps": truth["yaw_rate_rps"],
        "v_ox_mps": truth["v_fwd_mps"],
        "v_ox_est_mps": float(t.get("v_ox_mps", 0.0)),
        "delta_f_rad": joints["front_steer"],
        "delta_r_rad": joints["rear_steer"],
        "delta_r_cmd_rad": float(t.get("delta_r_cmd_rad", 0.0)),
        "omega_r_rps": omega_r,
        "tau_drive_nm": float(t.get("tau_drive_nm", 0.0)),
        "tau_fore_aft_nm": float(t.get("tau_fore_aft_nm", 0.0)),
        "p1y_m": float(t.get("p1y_m", 0.0)),
        "p1yd_m": float(t.get("p1yd_m", 0.0)),
        "v_by_mps": float(t.get("v_by_mps", 0.0)),
        "v_byd_mps": float(t.get("v_byd_mps", 0.0)),
        "v_ry_mps": float(t.get("v_ry_mps", 0.0)),
        "theta_cpg_rad": float(t["theta_cpg_rad"]),
        "limbs": t["limbs"],
        "neck": {"yaw_rad": joints["neck_yaw"], "pitch_rad": joints["neck_pitch"],
                 "yaw_cmd_rad": t["neck"]["yaw_rad"], "pitch_cmd_rad": t["neck"]["pitch_rad"]},
        "envelope": {
            "roll_budget_rad": env.roll_budget_rad,
            "steer_limit_rad": env.steer_limit_rad,
            "limiting": env.limiting,
            "limited": list(env.limited),
            "predicted_roll_rad": env.predicted_roll_rad,
            "predicted_yaw_rate_rps": env.predicted_yaw_rate_rps,
            "speed_limit_mps": env.speed_limit_mps,
            "admissible": env.admissible,
            "road_tilt_rad": env.road_tilt_rad,
        },
        "gains": tw.controller.gain_schedule.current.as_dict(),
        "law": tw.control_config.locomotion_law,
        "controller": tw.control_config.controller,
        "fallen": t["mode"] == "fallen",
        "outrigger_contact": truth["outrigger_contact"],
        "outrigger_events": truth["outrigger_events"],
        "outrigger_limit_rad": float(tw.table1.outrigger_angle_rad),
        "rider": {
            "present": tw.rider_present,
            "lean_rad": joints.get("rider_lean", 0.0),
            "lean_cmd_rad": tw.rider_input.lean_rad,
            "throttle": tw.rider_input.throttle,
            "steer": tw.rider_input.steer,
        },
        "remote": {"enabled": tw.remote.enabled, "p1yd_m": tw.remote.p1yd_m,
                   "throttle": tw.remote.throttle, "steer": tw.remote.steer},
        "support": bool(tw.support_requested),
        "base": {"pos_m": truth["base_pos_m"], "quat_wxyz": truth["base_quat_wxyz"]},
        "joints": joints,
    }
