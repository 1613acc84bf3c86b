"""Each benchmark runs end to end on a short setting and writes well-formed results (figures: docs/PERFORMANCE.md)."""

from __future__ import annotations

import json

import pytest

from bench import batch, campaign, flood, latency, load, loop, memory, physics, plant, recording
from bench.common import RESULTS


def _result(name):
    data = json.loads((RESULTS / f"{name}.json").read_text())
    assert data["benchmark"] == name and data["machine"]["cores"] >= 1
    return data


def test_loop_benchmark_reports_both_rates_and_their_ratio():
    res = loop.run(short=True)
    data = _result("loop")
    assert data["bare_mj_step_rtf"] > 0 and data["twin_step_rtf"] > 0
    assert data["ratio_wall_per_sim_s_twin_over_bare"] == pytest.approx(res["bare_mj_step_rtf"] / res["twin_step_rtf"], rel=1e-9)


def test_latency_benchmark_measures_both_paths():
    latency.run(short=True)
    data = _result("latency")
    for path in ("zenoh_cmd_to_state", "rest_cmd_to_state"):
        assert data[path]["n"] + data[path]["lost"] == data["commands_per_path"]
        assert 0 < data[path]["p50_ms"] <= data[path]["p99_ms"] <= data[path]["max_ms"]
    assert data["state_rate_hz"] > 0


def test_load_benchmark_reports_rtf_rates_latency_and_memory():
    load.run(short=True)
    data = _result("load")
    assert data["real_time_factor"] > 0 and data["state_publish_rate_hz"] > 0
    assert len(data["ws_messages_per_client_per_s"]) == data["ws_clients"]
    assert data["rest_requests"] > 0 and data["rest_latency"]["n"] == data["rest_requests"]
    assert set(data["peak_rss_mb"]) == {"twin", "api", "viewer"} and all(v > 10 for v in data["peak_rss_mb"].values())


def test_memory_benchmark_reports_a_slope():
    memory.run(short=True)
    data = _result("memory")
    assert data["sim_minutes"] >= 1.5 and data["peak_rss_mb"] > 10
    assert isinstance(data["slope_after_first_minute_mb_per_sim_min"], float)


def test_campaign_benchmark_reports_batched_and_lone_throughput_against_the_physics_floor():
    res = campaign.run(short=True)
    data = _result("campaign")
    assert data["simulated_s"] == pytest.approx(data["simulated_s_alone"])  # the same rides both ways
    assert sum(data["batches"]) == data["rides"]
    floor = data["physics_floor"]["sim_s_per_wall_s"]
    assert data["batched"]["sim_s_per_wall_s"] < floor and data["alone"]["sim_s_per_wall_s"] < floor  # nothing beats the physics alone
    assert data["batched_over_floor"] == pytest.approx(res["batched"]["sim_s_per_wall_s"] / floor, abs=2e-3)


def test_batch_benchmark_reports_the_cost_per_robot_as_the_batch_grows():
    batch.run(short=True)
    data = _result("batch")
    assert [r["n"] for r in data["batches"]] == [1, 4, 16]
    assert all(r["wall_over_physics"] > 1.0 and r["physics_ms_per_robot_per_sim_s"] > 0 for r in data["batches"])
    assert data["lone_twin_ms_per_sim_s"] > data["lone_physics_ms_per_sim_s"] > 0


def test_flood_benchmark_compares_real_time_under_a_1000_per_second_flood_with_rest():
    res = flood.run(short=True)
    data = _result("flood")
    assert data["zenoh_rate_hz"] > 500
    assert data["rtf_ratio_flood_over_rest"] == pytest.approx(res["rtf_under_flood"] / res["rtf_at_rest"], rel=1e-9)
    assert data["rest_status_counts"].get("429", 0) > 0 and data["throttle_after_flood"] == 0.0


def test_recording_benchmark_compares_real_time_with_and_without_recording():
    res = recording.run(short=True)
    data = _result("recording")
    assert data["rtf_ratio_recording_over_not"] == pytest.approx(res["rtf_recording"] / res["rtf_without_recording"], rel=1e-9)
    assert data["messages"] > 100 * data["seconds_each"] * 0.9 and data["file_bytes"] > 0


def test_plant_benchmark_compares_the_split_plant_with_the_in_process_one():
    res = plant.run(short=True)
    data = _result("plant")
    assert data["identical_states"] is True  # lock-step: the split run is the in-process run
    assert res["inprocess_rtf"] > 0 and res["process_rtf"] > 0
    assert res["control_tick_round_trip"]["n"] == pytest.approx(600 * res["sim_s"], rel=0.02)


def test_physics_benchmark_steps_each_plant_in_the_thread_pool_exactly_as_alone():
    physics.run(short=True)
    data = _result("physics")
    assert [row["n"] for row in data["sizes"]] == [1, 4, 16]
    for row in data["sizes"]:
        for name in ("serial", "threads", "rollout"):
            assert row[name]["us_per_robot_tick"] > 0 and row[name]["batch_sim_s_per_wall_s"] > 0
        # Each plant owns its MjData in the pool: the batch changes nothing in any plant's states.
        assert row["threads"]["max_abs_qpos_diff_from_serial"] == 0.0
