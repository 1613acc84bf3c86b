"""The OpenAPI document is the contract (issue 14, item 7): schemathesis, with all its checks, fuzzes
the running service from /openapi.json and must find nothing (no 500, no undocumented status, no
response off its schema, no valid request refused, no invalid one accepted); the twin keeps running."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.io  # servers or a browser, no wall-clock rate: `make test` runs these files two at a time (Makefile)

FUZZ_SECONDS = 60
CONFIG = Path(__file__).with_name("schemathesis.toml")  # one documented exception: POST /api/gains


def _schemathesis() -> str:
    exe = Path(sys.executable).with_name("schemathesis")
    return str(exe) if exe.exists() else shutil.which("schemathesis")


def test_the_openapi_document_validates_and_every_422_is_documented_as_sent(service):
    doc = service.client.get("/openapi.json").json()
    assert doc["components"]["schemas"]["ValidationFailed"]["properties"]["detail"]["type"] == "string"
    throttle = doc["components"]["schemas"]["RiderCommand"]["properties"]["throttle"]
    assert (throttle["minimum"], throttle["maximum"]) == (-1.0, 1.0)
    for path, ops in doc["paths"].items():
        for method, op in ops.items():
            assert "421" in op["responses"], (method, path)
            if method == "post":
                assert {"403", "413", "415", "422"} <= set(op["responses"]), (method, path)


def test_schemathesis_with_all_checks_finds_nothing(service, tmp_path):
    exe = _schemathesis()
    assert exe, "schemathesis is a test dependency (pyproject [test])"
    t_before = service.state()["t"]
    r = subprocess.run(
        [exe, "--config-file", str(CONFIG), "run", service.base + "/openapi.json", "--checks", "all", "--max-time", str(FUZZ_SECONDS),
         "--workers", "1", "--seed", "14", "--no-color", "--report", "junit", "--report-dir", str(tmp_path)],
        capture_output=True, text=True, timeout=FUZZ_SECONDS + 120, cwd=tmp_path,
    )
    tail = r.stdout[-4000:]
    assert r.returncode == 0, tail
    assert " passed" in tail and "failed" not in tail.split("SUMMARY")[-1].lower(), tail
    # The fuzzer pushed, drove, paused and reset it (t may start again from 0): the simulation is alive.
    s = service.state()
    assert t_before >= 0.0 and math.isfinite(s["t"]) and math.isfinite(s["roll_rad"])
    service.client.post("/api/sim/resume", json={})
    t_resumed = service.state()["t"]
    deadline = time.monotonic() + 5.0
    while service.state()["t"] <= t_resumed and time.monotonic() < deadline:
        time.sleep(0.05)
    assert service.state()["t"] > t_resumed  # it runs on after the fuzzing
    service.client.post("/api/sim/reset", json={"rider": True})
