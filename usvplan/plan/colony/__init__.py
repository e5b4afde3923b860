"""LF-ACO's ant colony: the leader's cell path on the grid (paper sections 3-4).

:mod:`.heuristic` (eq. 6-8), :mod:`.ant` (the compiled walk, eq. 4), :mod:`.lfaco` (the colony's
iterations and pheromone, eq. 2-17), :mod:`.window` (the block of the chart its state covers:
the start's water and a rim), :mod:`.costs` (time costs in a current), :mod:`.refine` (its
path refined for time in a corridor).

Imports the plan's ground (:mod:`usvplan.plan.params`, :mod:`~usvplan.plan.moves`,
:mod:`~usvplan.plan.jit`); never the track, fleet or safety stages.
"""
