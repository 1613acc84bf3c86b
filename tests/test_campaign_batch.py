"""A campaign rides in batches (twin.campaign.ride.run_rides), and each ride's record is the one it has alone."""

from __future__ import annotations

import json

import pytest

from twin.campaign.ride import ride_seed, run_ride, run_rides
from twin.campaign.runner import batches

pytestmark = pytest.mark.sim  # simulation only: `make test` runs these files in parallel (Makefile)


def _same(a: dict, b: dict) -> bool:
    return json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)


@pytest.mark.parametrize("profile,controller", [("aggressive", "protected"), ("riderless", "protected"), ("aggressive", "paper")])
def test_rides_in_a_batch_give_the_records_and_traces_they_give_alone(profile, controller):
    """Five seeded rides of 15 s with varied plants: the batch's records (figures, modes, 10 Hz roll,
    the input trace a failing ride would be replayed from) equal each ride's alone, key for key. With
    the paper's controller rides capsize and leave the batch early; the others ride on unchanged."""
    seeds = [ride_seed(profile, i, 1) for i in range(5)]
    alone = [run_ride(profile, s, 15.0, keep_trace="always", controller=controller) for s in seeds]
    together = run_rides([(profile, s) for s in seeds], 15.0, keep_trace="always", controller=controller)
    assert all(_same(a, b) for a, b in zip(alone, together))
    if controller == "paper":
        assert any(r["capsized"] for r in alone) and not all(r["capsized"] for r in alone)


def test_a_profiles_rides_are_split_evenly_into_batches_of_at_most_64():
    groups = batches(["cautious", "riderless"], 200, seed=1)
    assert [len(g) for g in groups] == [50, 50, 50, 50] * 2
    assert [r[1] for g in groups[:4] for r in g] == list(range(200))  # every ride once, in order
    assert all(len({r[0] for r in g}) == 1 for g in groups)  # one profile per batch
    assert [len(g) for g in batches(["newcomer"], 10, seed=0)] == [10]
