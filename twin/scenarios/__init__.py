"""Scenarios of the paper's Result section, run faster than real time.

`twin-scenario NAME` prints one JSON line of metrics and writes PNG plots.
Each scenario returns its metrics and the checks (pass bars) it is held to;
tests/test_twin_scenarios.py asserts the checks.
"""

from twin.scenarios.library import SCENARIOS, ScenarioResult, run_scenario

__all__ = ["SCENARIOS", "ScenarioResult", "run_scenario"]
