"""``usvplan fleets``: list the bundled formations, each with an ASCII sketch."""

from __future__ import annotations

import argparse
import math


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Register ``usvplan fleets``."""
    p = sub.add_parser(
        "fleets",
        help="list the bundled formations (for --fleet) with a sketch of each",
        description="List the bundled formations with their followers' desired angle φ_d and "
        "distance l_d to the leader (paper eq. 19; φ_d = 0 is straight behind, negative to "
        "port, l_d in units of --spacing-m/--spacing-cells) and a sketch with the leader L "
        "heading up the page. A fleet JSON file gives the same fields for a custom formation.",
    )
    p.add_argument("names", nargs="*", metavar="NAME", help="only these formations")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    """Print the formations."""
    from usvplan.plan.formation import (
        BUNDLED_FORMATIONS,
        DESCRIPTIONS,
        ascii_sketch,
        formation_by_name,
    )

    names = list(args.names) or list(BUNDLED_FORMATIONS)
    formations = [formation_by_name(n) for n in names]  # ParameterError names a bad one
    blocks = []
    for f in formations:
        lines = [f"{f.name}: {f.size} vessel{'s' if f.size > 1 else ''} - {DESCRIPTIONS[f.name]}"]
        lines.append(f"  L  {f.leader_name}  (leader, max {f.leader_max_speed_mps:g} m/s)")
        for k, s in enumerate(f.followers, start=1):
            lines.append(
                f"  {k % 10}  {s.name}  φ_d {math.degrees(s.angle_rad):+.0f}°  "
                f"l_d {s.distance:.3g}  max {s.max_speed_mps:g} m/s"
            )
        lines.extend(("      " + row).rstrip() for row in ascii_sketch(f).splitlines())
        blocks.append("\n".join(lines))
    print("\n\n".join(blocks))
    return 0
