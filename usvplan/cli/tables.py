"""Plain-text tables of a run's results for the terminal."""

from __future__ import annotations

from usvplan.export.run import RunOutcome


def _m(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f}"


def _spans(spans: object) -> str:
    """``[[t0, t1], ...]`` as ``t0-t1 s, ...``."""
    return ", ".join(f"{a:.0f}-{b:.0f} s" for a, b in spans) if isinstance(spans, list) else ""


def strategy_lines(resolved: dict[str, object]) -> list[str]:
    """Which follower strategy the plan used and where, when it is not the plain one (issue 20)."""
    kind = resolved.get("follower_strategy")
    if kind is None:
        return []
    why = ""
    if "track_followers_failed" in resolved:
        why = f" (track followers could not hold: {resolved['track_followers_failed']})"
    elif kind == "time gap":
        why = " behind their places where rigid slots on one clock could not hold"
    lines = [f"followers: {kind}{why}"]
    got = resolved.get("strategy_candidates")
    if isinstance(got, dict):
        lines.append("  candidates: " + "; ".join(
            f"{k} failed" if "failed" in v else f"{k} arrives {v['arrival_s']:.0f} s"
            for k, v in got.items()))  # fmt: skip
    for key, what in (("single_file_s", "single file"), ("time_gap_s", "behind its place")):
        spans = resolved.get(key)
        if isinstance(spans, dict):
            for name, s in spans.items():
                if s:
                    lines.append(f"  {name} {what}: {_spans(s)}")
    if resolved.get("leader_waits_s"):
        waits = _spans(resolved['leader_waits_s'])
        lines.append(f"  leader waits for the fleet to re-form: {waits}")
    return lines


def room_lines(resolved: dict[str, object]) -> list[str]:
    """The formation's figures where the water had room for it, when it lacked room somewhere."""
    share = resolved.get("room_time_share")
    mean = resolved.get("formation_error_mean_with_room_m")
    top = resolved.get("formation_error_max_with_room_m")
    out = resolved.get("out_of_formation_share_with_room")
    if not isinstance(share, float) or share >= 1.0 or mean is None or top is None:
        return []
    return [f"where the water had room for the formation ({share:.0%} of the voyage): "
            f"formation error mean {mean:.2f} m / max {top:.2f} m, "
            f"out of formation {out:.0%}"]  # fmt: skip


def plan_table(outcome: RunOutcome) -> str:
    """Per-vessel lengths and turns (paper Table 4 columns), then the fleet's metrics."""
    plan = outcome.plan
    rows = [("vessel", "role", "length raw m", "length m", "turns raw", "turns", "arrive s")]
    for t in plan.tracks:
        arrive = t.waypoints[-1].t_s if t.waypoints else float(t.times_s[-1])
        rows.append(
            (
                t.name,
                t.role,
                f"{t.length_raw_m:.2f}",
                f"{t.length_m:.2f}",
                str(t.turns_raw),
                str(t.turns),
                f"{arrive:.1f}",
            )
        )
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = [
        "  ".join(
            cell.rjust(w) if i > 1 else cell.ljust(w)
            for i, (cell, w) in enumerate(zip(row, widths, strict=True))
        )
        for row in rows
    ]
    m = plan.metrics
    lines += [
        "",
        f"runtime {m.runtime_s:.2f} s, {m.iterations} iterations, best at iteration "
        f"{m.best_iteration}, {m.arrival_rate:.0%} of ants arrived in the last",
        f"min separation {_m(m.min_separation_m)} m, min clearance {m.min_clearance_m:.2f} m, "
        f"formation error mean {m.formation_error_mean_m:.2f} m / max "
        f"{m.formation_error_max_m:.2f} m, out of formation {m.out_of_formation_share:.0%}",
    ]
    resolved = plan.parameters.get("resolved")
    lines += room_lines(resolved if isinstance(resolved, dict) else {})
    lines += strategy_lines(resolved if isinstance(resolved, dict) else {})
    if outcome.simulation is not None:
        s = outcome.simulation
        lines.append(
            f"simulated: min separation {_m(s.min_separation_m)} m, "
            f"min clearance {s.min_clearance_m:.2f} m, no violations"
        )
    if plan.interrupted:
        lines.append("interrupted: this is the best plan found before Ctrl-C")
    lines.append(f"wrote {outcome.run_dir}/: " + ", ".join(p.name for p in outcome.files))
    return "\n".join(lines)
