"""From cells to a sailable line: pruning, the taut string, arcs, the leader's and fleet's routes.

:mod:`.prune` (TPOA, eq. 20), :mod:`.taut` (the shortest line in a corridor of the cells),
:mod:`.smooth` (tangent arcs, eq. 21-25), :mod:`.clearance` (keeping a track off the land),
:mod:`.leader_route` and :mod:`.fleet_route` (the leader's route, alone or with room for the
formation).

Imports :mod:`usvplan.plan.safety` (the exact distance to land) and the plan's ground; never the
colony or the fleet stage.
"""
