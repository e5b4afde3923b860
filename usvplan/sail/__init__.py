"""The ground station: sail a plan with ``usvplan run`` over MAVLink, and report the voyage.

:mod:`.link` (one vessel's MAVLink link), :mod:`.fleet` (every link together), :mod:`.run_folder`
(what a run folder gives the voyage), :mod:`.plan_clock` (where a vessel should be),
:mod:`.control` (the speed law), :mod:`.rules` (what holds the fleet), :mod:`.voyage_state` and
:mod:`.supervisor` (the voyage step by step), :mod:`.voyage_log`, :mod:`.voyage_read` and
:mod:`.voyage_report` (the voyage MCAP), :mod:`.live_table`.

Imports the exporters (mission items, upload's link helpers) and the planner's values; never the
simulated vessel (:mod:`usvplan.simboat`): a real boat is on the other end of the link.
"""
