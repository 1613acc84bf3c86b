"""Robustness campaigns: seeded rider profiles on varied plants, in parallel (issue 15).

    twin-campaign run --profiles cautious,newcomer --rides 200 --seconds 60 --out campaign
    twin-campaign replay campaign/failing/<ride>.json
"""

from twin.campaign.profiles import PROFILES, make_profile
from twin.campaign.ride import run_ride
from twin.campaign.runner import run_campaign, summarize
from twin.campaign.trace import InputTrace, Plant, replay

__all__ = ["PROFILES", "make_profile", "run_ride", "run_campaign", "summarize", "InputTrace", "Plant", "replay"]
