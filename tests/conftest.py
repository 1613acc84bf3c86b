"""Shared fixtures. Every test uses real components (MuJoCo, Zenoh, uvicorn, Chromium)."""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ARTIFACTS = REPO / "test-artifacts"


@pytest.fixture(scope="session")
def artifacts_dir() -> Path:
    ARTIFACTS.mkdir(exist_ok=True)
    return ARTIFACTS


@pytest.fixture(scope="module")
def service():
    """The whole service (launcher, twin, API; no 3D view), online, stopped within 5 s after the module."""
    from server.testing import running_service

    with running_service() as s:
        yield s


@pytest.fixture(scope="module")
def zenoh_client(service):
    """A Zenoh client session on the module's service and the events it has heard (a list that grows)."""
    import json
    import time

    import zenoh

    from twin.bus import Topics, zenoh_config

    session = zenoh.open(zenoh_config(connect=[service.endpoint]))
    events: list = []
    sub = session.declare_subscriber(Topics(service.prefix).events, lambda s: events.append(json.loads(s.payload.to_bytes())))
    time.sleep(0.5)
    yield session, events
    sub.undeclare()
    session.close()
