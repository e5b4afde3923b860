"""The fleet: followers in formation, the common clock, and one plan run end to end.

:mod:`.orchestrate` runs the stages (colony, leader route, followers, schedule, checks);
:mod:`.setup` and :mod:`.stage` are its values and the ``FollowerStage`` protocol;
:mod:`.track_followers` (slots along the leader's smoothed track) and :mod:`.grid_fleet` with
:mod:`.followers` (the paper's tick-by-tick grid followers, eq. 18-19) are the two strategies;
:mod:`.timing` and :mod:`.schedule` put every vessel on one clock; :mod:`.checks` gates the
result on the exact safety checks; :mod:`.room` gives the formation's figures where the water
had room for it.

Imports every other planning stage; nothing in :mod:`usvplan.plan` imports it.
"""

from usvplan.plan.fleet.orchestrate import plan_fleet, validate_endpoints

__all__ = ["plan_fleet", "validate_endpoints"]
