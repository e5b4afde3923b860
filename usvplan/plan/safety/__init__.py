"""What keeps a plan safe: exact land, clearance and separation checks, and the simulated boats.

:mod:`.checks` (segments against land squares, vessel pairs on their clocks),
:mod:`.square_distance` (the compiled segment-to-square distance), :mod:`.simulate` (each vessel
sailed as a unicycle with line-of-sight guidance, to catch what a real boat would do off its line),
:mod:`.land_window` (the land near a simulated vessel, on a window of the chart),
:mod:`.flow_field` (the current where a simulated vessel is).

Imports the plan's ground only (:mod:`usvplan.plan.moves`, :mod:`~usvplan.plan.formation`,
:mod:`~usvplan.plan.jit`); never the colony, track or fleet stages, so every stage may call it.
"""
