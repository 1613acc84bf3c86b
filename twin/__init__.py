"""Koraidon digital twin: MuJoCo model, sensors, closed loop, service process."""
