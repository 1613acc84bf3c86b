"""The robustness campaign as a product feature (small settings; `make campaign` runs the full one)."""

from __future__ import annotations

import json
import math
import secrets
import subprocess
from pathlib import Path
import sys

import pytest

from twin.campaign import PROFILES, InputTrace, make_profile, replay, run_campaign, run_ride
from twin.campaign.ride import ride_seed, vary_plant

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)

SUMMARY_KEYS = {"rides", "capsized", "contact_free", "peak_roll_p50_rad", "peak_roll_max_rad"}


@pytest.fixture(scope="module")
def small_campaign(tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    summary = run_campaign(list(PROFILES), rides=2, seconds=8.0, workers=2, out=out, progress=False)
    return out, summary


def test_a_small_campaign_writes_the_summary_the_rides_and_the_report(small_campaign):
    out, summary = small_campaign
    assert set(summary["profiles"]) == set(PROFILES)
    for name, p in summary["profiles"].items():
        assert SUMMARY_KEYS <= set(p), name
        assert p["rides"] == 2
        assert 0 <= p["capsized"] <= 2 and 0 <= p["contact_free"] <= 2
        assert 0.0 <= p["peak_roll_p50_rad"] <= p["peak_roll_max_rad"]
    assert json.loads((out / "summary.json").read_text()) == summary
    lines = [json.loads(x) for x in (out / "rides.jsonl").read_text().splitlines()]
    assert len(lines) == 2 * len(PROFILES)
    for r in lines:
        assert {"rider_mass_kg", "cog_height_offset_m", "imu_roll_bias_rad", "gyro_bias_rps", "noise_scale"} <= set(r["plant"])
        failed = r["capsized"] or not r["contact_free"]
        assert ("trace_file" in r) == failed  # every failing ride keeps its input trace, only those
        if failed:
            assert InputTrace.load(out / r["trace_file"]).meta["profile"] == r["profile"]
    png = (out / "report.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 20_000
    assert summary["workers"] == 2 and summary["sim_s_per_wall_s"] > 0


def test_rider_profiles_are_seeded_people():
    for name in PROFILES:
        a, b = make_profile(name, 5), make_profile(name, 5)
        state = {"v_ox_mps": 0.0}
        seq_a = [a(state) for _ in range(500)]
        assert seq_a == [b(state) for _ in range(500)]
        assert seq_a != [make_profile(name, 6)(state) for _ in range(500)]


def test_plant_variations_cover_the_issue_ranges():
    plants = [vary_plant("cautious", True, ride_seed("cautious", i)) for i in range(200)]
    masses = [p.rider_mass_kg for p in plants]
    cogs = [p.cog_height_offset_m for p in plants]
    assert 45.0 <= min(masses) < 50.0 and 105.0 < max(masses) <= 110.0
    assert -0.05 <= min(cogs) < -0.04 and 0.04 < max(cogs) <= 0.05
    noise = [p.sensors["gyro_noise_rps"] / 0.002 for p in plants]
    assert 1.0 <= min(noise) and max(noise) <= 2.0 and max(noise) > 1.9
    slopes = [p for p in plants if p.terrain == "cross_slope"]
    assert 0.15 < len(slopes) / len(plants) < 0.35  # a quarter on a cross slope ...
    assert all(abs(p.terrain_angle_rad) <= math.radians(2.0) for p in slopes)  # ... of up to +-2 deg
    assert min(p.terrain_angle_rad for p in slopes) < 0.0 < max(p.terrain_angle_rad for p in slopes)


HELD_OUT_SEED = 3  # never tuned on (docs/ROBUSTNESS.md: tuning on seed 0, reporting on seed 1)


def test_a_held_out_campaign_on_every_profile_rides_without_a_capsize(tmp_path, capsys):
    """10 rides x 30 s per profile on seed 3, the protected controller: no capsize anywhere; the
    contact-free counts are printed (the targets are the full campaign's, docs/ROBUSTNESS.md)."""
    summary = run_campaign(list(PROFILES), rides=10, seconds=30.0, workers=2, out=tmp_path, progress=False,
                           seed=HELD_OUT_SEED, report=False)
    counts = {n: (p["contact_free"], p["rides"]) for n, p in summary["profiles"].items()}
    with capsys.disabled():
        print("\nheld-out seed 3, contact-free rides:", ", ".join(f"{n} {c}/{r}" for n, (c, r) in counts.items()))
    assert all(p["capsized"] == 0 for p in summary["profiles"].values()), summary["profiles"]


def test_an_input_trace_re_simulates_exactly_every_field_equal(tmp_path):
    rec = run_ride("newcomer", 11, 6.0, keep_trace="always")
    path = InputTrace.from_json(rec["trace"]).save(tmp_path / "ride.json")
    final_a, states_a = replay(InputTrace.load(path), every_s=1.0)
    final_b, states_b = replay(InputTrace.load(path), every_s=1.0)
    assert states_a == states_b and final_a == final_b  # same state at the same t, every field
    assert final_a["t"] == pytest.approx(rec["seconds"])
    assert abs(final_a["roll_rad"]) <= rec["peak_roll_rad"] + 1e-12


def test_the_replay_cli_re_simulates_a_failing_ride_file(tmp_path):
    rec = run_ride("aggressive", 3, 4.0, keep_trace="always")
    path = InputTrace.from_json(rec["trace"]).save(tmp_path / "ride.json")
    out = subprocess.run([sys.executable, "-m", "twin.campaign.cli", "replay", str(path), "--fields", "all"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    state = json.loads(out.stdout)
    assert state == replay(InputTrace.load(path))


@pytest.mark.parametrize("content,message", [
    ("not json", "not JSON"),
    (json.dumps({"format": "something else"}), "not a koraidon-input-trace"),
    (json.dumps({"format": "koraidon-input-trace", "version": 99, "tick_s": 0.01}), "version"),
])
def test_a_bad_trace_file_gets_a_clear_error_and_exit_2(tmp_path, content, message):
    path = tmp_path / "bad.json"
    path.write_text(content)
    out = subprocess.run([sys.executable, "-m", "twin.campaign.cli", "replay", str(path)], capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and message in out.stderr


@pytest.mark.parametrize("args", [["--profiles", "reckless"], ["--rides", "0"], ["--workers", "-1"]])
def test_bad_campaign_arguments_are_refused(args, tmp_path):
    out = subprocess.run([sys.executable, "-m", "twin.campaign.cli", "run", *args, "--out", str(tmp_path)],
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and out.stderr


RAY_IN_A_LOOPBACK_NAMESPACE = """
set -e
ip link set lo up
export RAY_AUTH_TOKEN={token}
{ray} start --head --node-ip-address=127.0.0.1 --port=6379 --include-dashboard=false --num-cpus=2 --disable-usage-stats >/dev/null
trap '{ray} stop >/dev/null 2>&1' EXIT
{py} -m twin.campaign.cli run --profiles cautious,riderless --rides 2 --seconds 4 --ray 127.0.0.1:6379 --out {out} --quiet
"""


def test_the_same_campaign_runs_on_a_ray_cluster(tmp_path):
    """A real Ray head and the campaign as its driver, in a network namespace whose only interface
    is loopback: Ray listens on all interfaces, and there that is 127.0.0.1 alone."""
    import shutil

    import ray  # noqa: F401  (the cluster extra: make test installs it)

    ray_cli = Path(sys.executable).with_name("ray")
    # Ray's token authentication is on by default: the head and the driver share a fresh token
    # (in the environment, so nothing is written to ~/.ray on the machine that runs the tests).
    token = secrets.token_hex(32)
    script = RAY_IN_A_LOOPBACK_NAMESPACE.format(ray=ray_cli, py=sys.executable, out=tmp_path / "ray", token=token)
    assert shutil.which("unshare"), "the Ray test needs util-linux unshare (a private network namespace)"
    out = subprocess.run(["unshare", "--net", "sh", "-c", script], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    summary = json.loads((tmp_path / "ray" / "summary.json").read_text())
    run_campaign(["cautious", "riderless"], rides=2, seconds=4.0, workers=1, out=tmp_path / "local",
                         progress=False, report=False)
    assert summary["ray"] == "127.0.0.1:6379" and summary["profiles"]["cautious"]["rides"] == 2
    rides = lambda d: sorted(json.loads(x)["peak_roll_rad"] for x in (d / "rides.jsonl").read_text().splitlines())  # noqa: E731
    assert rides(tmp_path / "ray") == rides(tmp_path / "local")  # the same rides, wherever they ran
