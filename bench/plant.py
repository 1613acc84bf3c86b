"""The plant in its own process against the plant in this one: real-time factor and control-tick latency.

The same ride (the `ride` scenario's speeds) on Twin(plant="inprocess") and Twin(plant="process"),
interleaved in 1 s chunks so that machine noise hits both alike. The split mode's latency is the
lock-step round trip of one control tick: publish commands on koraidon/robot/commands, the plant
applies them, steps 2 ms of physics, samples the sensors and publishes them on
koraidon/robot/sensors, received back in the controller process.
"""

from __future__ import annotations

import time

from bench.common import percentiles, write
from twin import Twin
from twin.scenarios.library import SpeedRider


def run(short: bool = False) -> dict:
    sim_s = 2.0 if short else 20.0
    here, there = Twin(seed=0), Twin(seed=0, plant="process")
    round_trips: list[float] = []
    exchange = there.backend._exchange

    def timed(*args, **kwargs):
        t0 = time.perf_counter()
        out = exchange(*args, **kwargs)
        round_trips.append(time.perf_counter() - t0)
        return out

    there.backend._exchange = timed
    try:
        riders = {id(tw): SpeedRider(tw) for tw in (here, there)}
        states = {id(tw): tw.state() for tw in (here, there)}
        wall = {id(here): 0.0, id(there): 0.0}
        identical = True
        t = 0.0
        while t < sim_s - 1e-9:
            for tw in (here, there):
                rider, t_chunk = riders[id(tw)], t
                t0 = time.perf_counter()
                for _ in range(100):  # 1 s of 10 ms steps
                    rider.v_target = 0.0 if t_chunk < 2.0 else 2.0 if t_chunk < 0.6 * sim_s else 1.0
                    rider(states[id(tw)])
                    states[id(tw)] = tw.step(0.01)
                    t_chunk += 0.01
                wall[id(tw)] += time.perf_counter() - t0
            identical = identical and states[id(here)] == states[id(there)]
            t += 1.0
        res = {
            "sim_s": sim_s,
            "inprocess_rtf": sim_s / wall[id(here)],
            "process_rtf": sim_s / wall[id(there)],
            "ratio_wall_process_over_inprocess": wall[id(there)] / wall[id(here)],
            "control_tick_round_trip": percentiles(round_trips),
            "messages_per_sim_s": len(round_trips) / sim_s,
            "identical_states": identical,
            "final_v_ox_mps": states[id(there)]["v_ox_mps"],
        }
    finally:
        there.close()
    write("plant", res)
    return res


if __name__ == "__main__":
    run()
