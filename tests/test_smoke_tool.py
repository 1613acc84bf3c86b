"""`koraidon-smoke` (issue 14, item 6) against real services: it passes a healthy one (with a token
too), fails a service whose dead-man watchdog is broken with a readable line, fails one that answers
500, and writes JUnit XML."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET

import pytest
import uvicorn
from fastapi import FastAPI
from fastapi.responses import JSONResponse

from server.testing import REPO, Service, free_port


def smoke(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "server.smoke", *args], cwd=REPO, capture_output=True, text=True, timeout=180)


def test_koraidon_smoke_passes_a_healthy_service_and_writes_junit(service, tmp_path):
    junit = tmp_path / "smoke.xml"
    r = smoke("--url", service.base, "--junit", str(junit))
    assert r.returncode == 0, r.stdout + r.stderr
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith(("PASS", "FAIL"))]
    assert len(lines) == 8 and all(ln.startswith("PASS") for ln in lines), r.stdout
    suite = ET.parse(junit).getroot()
    assert suite.get("tests") == "8" and suite.get("failures") == "0"
    assert {c.get("name") for c in suite} >= {"health", "websocket", "watchdog", "bad_input", "pause_resume"}


def test_koraidon_smoke_fails_a_service_whose_watchdog_is_broken_with_a_readable_line(tmp_path):
    broken = Service(extra=["--watchdog-s", "30"])  # a dead-man watchdog that does not act in time
    try:
        broken.wait_online()
        junit = tmp_path / "smoke.xml"
        r = smoke("--url", broken.base, "--junit", str(junit))
    finally:
        broken.stop()
    assert r.returncode == 1
    fail = [ln for ln in r.stdout.splitlines() if ln.startswith("FAIL")]
    assert len(fail) == 1 and "watchdog" in fail[0] and "no watchdog event" in fail[0], r.stdout
    failures = [c for c in ET.parse(junit).getroot() if c.find("failure") is not None]
    assert [c.get("name") for c in failures] == ["watchdog"]


@pytest.fixture
def answers_500():
    """A real HTTP server whose every route answers 500 (a broken deployment)."""
    app = FastAPI()

    @app.api_route("/{path:path}", methods=["GET", "POST"])
    def broken(path: str):
        return JSONResponse({"detail": "internal error"}, status_code=500)

    port = free_port()
    server = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    thread = threading.Thread(target=server.run, daemon=True)
    thread.start()
    while not server.started:
        time.sleep(0.05)
    yield f"http://127.0.0.1:{port}"
    server.should_exit = True
    thread.join(5)


def test_koraidon_smoke_fails_a_service_that_answers_500(answers_500):
    r = smoke("--url", answers_500)
    assert r.returncode == 1
    assert r.stdout.splitlines()[0] == "FAIL  health         GET /api/health answered 500: {\"detail\":\"internal error\"}", r.stdout


def test_koraidon_smoke_passes_a_service_with_a_token():
    r = smoke("--start", "--token", "smoke-tok")
    assert r.returncode == 0, r.stdout + r.stderr
    assert "8/8 checks passed" in r.stdout
