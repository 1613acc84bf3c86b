"""Koraidon digital twin: MuJoCo model, sensor layer, closed loop, service process."""

from twin.twin import Twin

__all__ = ["Twin"]
