"""The best of N seeds of one mission: ``usvplan plan ... --seeds N --keep best``.

The colony is stochastic, so more seeds give better routes. Each seed is an
ordinary run (:func:`usvplan.batch.mission.run_mission`) in its own folder, on
the executor; the best is the one whose whole fleet arrives first, then the
shortest summed fleet length, then the lowest seed (so the choice is
deterministic). ``keep="best"`` deletes the other folders and, when a final
folder is named, renames the best to it; a rename changes no file inside, so
the kept folder is byte for byte what ``usvplan plan --seed K`` writes alone.
"""

from __future__ import annotations

import contextlib
import shutil
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from usvplan.batch.executor import ExecutorSpec, run_tasks
from usvplan.batch.mission import MissionResult, Status, discard_unfinished, run_mission
from usvplan.errors import OutputError
from usvplan.export.run import RunRequest

Keep = Literal["best", "all"]


@dataclass(frozen=True, slots=True)
class SeedsOutcome:
    """Every seed's result (in seed order) and which one is best.

    Attributes
    ----------
    seeds : tuple of int
        The seeds run.
    results : tuple of MissionResult
        One a seed, same order.
    best : int or None
        Index of the best result; None when every seed failed.
    kept_dir : Path or None
        Where the best run is now.
    """

    seeds: tuple[int, ...]
    results: tuple[MissionResult, ...]
    best: int | None
    kept_dir: Path | None


def best_index(results: Sequence[MissionResult], seeds: Sequence[int]) -> int | None:
    """The best finished result: earliest fleet arrival, then shortest length, then lowest seed."""
    ranked = [
        (r.metrics.ranking_key, seed, i)
        for i, (r, seed) in enumerate(zip(results, seeds, strict=True))
        if r.status is Status.OK and r.metrics is not None
    ]
    return min(ranked)[2] if ranked else None


def _move_into_place(source: Path, target: Path) -> None:
    """Rename ``source`` to ``target`` (an old ``target`` is removed first: ``--force``)."""
    try:
        if target.exists():
            shutil.rmtree(target)
        source.rename(target)
    except OSError as exc:
        raise OutputError(
            f"{target}: cannot move the best run here from {source} ({exc.strerror or exc})"
        ) from None


def best_of_seeds(
    requests: Sequence[RunRequest],
    *,
    keep: Keep = "best",
    final_dir: Path | None = None,
    spec: ExecutorSpec | None = None,
    progress: bool = True,
) -> SeedsOutcome:
    """Run ``requests`` (one a seed, each with its own ``out_dir``) and keep the best.

    Parameters
    ----------
    requests : sequence of RunRequest
        The same mission with different seeds and run folders.
    keep : {"best", "all"}
        Delete every folder but the best's, or keep them all.
    final_dir : Path, optional
        With ``keep="best"``: rename the best folder to this one.
    spec : ExecutorSpec, optional
        Where to run (default: a local cluster).
    progress : bool
        Show a bar counting finished seeds.

    Raises
    ------
    OutputError
        A seed's folder or ``final_dir`` exists and the requests do not force, or
        ``final_dir`` cannot be written.
    """
    folders = [r.out_dir for r in requests] + ([] if final_dir is None else [final_dir])
    taken = [f for f in folders if f.exists()]
    if taken and not requests[0].force:  # as execute_run would say, before any seed runs
        raise OutputError(
            f"{taken[0]}: run folder already exists; "
            "choose another --out or pass --force to replace it"
        )
    spec = spec or ExecutorSpec()
    existed = [r.out_dir.exists() for r in requests]
    try:
        results = run_tasks(
            run_mission, list(requests), scheduler=spec.scheduler, workers=spec.workers,
            progress=progress, desc="seeds",
        )  # fmt: skip
    except BaseException:  # Ctrl-C: finished seeds stay whole, unfinished ones leave nothing
        for request, was_there in zip(requests, existed, strict=True):
            discard_unfinished(request.out_dir, existed_before=was_there)
        raise
    seeds = tuple(r.seed for r in requests)
    best = best_index(results, seeds)
    kept: Path | None = None if best is None else requests[best].out_dir
    if keep == "best":
        for i, result in enumerate(results):
            if i != best and result.status is Status.OK:
                with contextlib.suppress(OSError):
                    shutil.rmtree(requests[i].out_dir)
        if kept is not None and final_dir is not None:
            _move_into_place(kept, final_dir)
            kept = final_dir
    return SeedsOutcome(seeds, tuple(results), best, kept)
