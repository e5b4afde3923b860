"""One mission of a batch: the ``usvplan plan`` pipeline on a worker, its outcome as a value.

:func:`run_mission` calls :func:`usvplan.export.run.execute_run`, the very
function ``usvplan plan`` calls, so a mission's run folder is byte for byte
the one ``usvplan plan`` writes alone with the same inputs and seed. What
``usvplan plan`` would print as its one error line becomes the mission's
``reason``, and the other missions go on.
"""

from __future__ import annotations

import json
import shutil
from dataclasses import dataclass
from enum import Enum
from pathlib import Path

from usvplan.errors import InputFileError, SafetyError, UsvplanError
from usvplan.export.run import RunOutcome, RunRequest, execute_run
from usvplan.export.summary import SUMMARY_FILE

#: How ``usvplan plan`` starts its stderr lines (cli.main); a failed mission's reason says the same.
PLAN_PREFIX = "usvplan plan"


class Status(Enum):
    """A mission's outcome."""

    OK = "ok"
    FAILED = "failed"
    INTERRUPTED = "interrupted"


@dataclass(frozen=True, slots=True)
class MissionMetrics:
    """A finished mission's figures (the summary.json values the summary table shows).

    Attributes
    ----------
    fleet_length_m : float
        Summed smoothed track length of every vessel, metres (plane frame).
    fleet_arrival_s : float
        When the last vessel reaches its goal, seconds from the start.
    formation_error_mean_m, formation_error_max_m : float
        Distance of the followers from their slots, metres (summary.json metrics).
    min_separation_m : float or None
        Closest approach of two vessels, metres; None for a single vessel.
    runtime_s : float
        The run's planning time, seconds (summary.json ``runtime_s``).
    best_iteration : int
        Colony iteration of the best leader path.
    arrival_rate : float
        Share of ants that reached the goal in the last iteration.
    """

    fleet_length_m: float
    fleet_arrival_s: float
    formation_error_mean_m: float
    formation_error_max_m: float
    min_separation_m: float | None
    runtime_s: float
    best_iteration: int
    arrival_rate: float

    @property
    def ranking_key(self) -> tuple[float, float]:
        """Best-of-seeds order: earliest fleet arrival, then shortest fleet length."""
        return (self.fleet_arrival_s, self.fleet_length_m)


@dataclass(frozen=True, slots=True)
class MissionResult:
    """What became of one mission.

    Attributes
    ----------
    status : Status
        ok, failed or interrupted.
    reason : str
        Empty when ok; else the line ``usvplan plan`` prints on stderr for it.
    run_dir : str
        The mission's run folder (written only when ok).
    metrics : MissionMetrics or None
        The mission's figures when ok.
    """

    status: Status
    reason: str
    run_dir: str
    metrics: MissionMetrics | None = None


def read_metrics(run_dir: Path) -> MissionMetrics:
    """The figures of a finished run folder, from its ``summary.json``.

    Raises
    ------
    InputFileError
        The summary is missing or is not a run summary.
    """
    path = run_dir / SUMMARY_FILE
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
        vessels, m = doc["vessels"], doc["metrics"]
        arrivals = [v["waypoints"][-1]["t_s"] if v["waypoints"] else v["times_s"][-1]
                    for v in vessels]  # fmt: skip
        return MissionMetrics(
            fleet_length_m=float(sum(v["length_m"] for v in vessels)),
            fleet_arrival_s=float(max(arrivals)),
            formation_error_mean_m=float(m["formation_error_mean_m"]),
            formation_error_max_m=float(m["formation_error_max_m"]),
            min_separation_m=m["min_separation_m"],
            runtime_s=float(m["runtime_s"]),
            best_iteration=int(m["best_iteration"]),
            arrival_rate=float(m["arrival_rate"]),
        )
    except (OSError, ValueError, KeyError, IndexError, TypeError) as exc:
        raise InputFileError(path, f"not a readable run summary ({exc})") from None


def failure(run_dir: str, exc: BaseException, *, line: str | None = None) -> MissionResult:
    """The failed result for ``exc``, its reason the line ``usvplan plan`` would print."""
    if line is not None:
        return MissionResult(Status.FAILED, line, run_dir)
    if isinstance(exc, UsvplanError):
        line = f"{PLAN_PREFIX}: error: {exc}"
    elif isinstance(exc, SafetyError):
        line = f"{PLAN_PREFIX}: safety check failed: {exc}"
    else:
        line = (
            f"{PLAN_PREFIX}: internal error: {type(exc).__name__}: {exc} "
            "(run with -vv for a traceback)"
        )
    return MissionResult(Status.FAILED, line, run_dir)


def outcome_result(outcome: RunOutcome) -> MissionResult:
    """The ok result of a finished run, its figures read back from the summary.json it wrote."""
    return MissionResult(Status.OK, "", str(outcome.run_dir), read_metrics(outcome.run_dir))


def run_mission(request: RunRequest) -> MissionResult:
    """Plan and export one mission as ``usvplan plan`` does; a failure becomes the result."""
    try:
        return outcome_result(execute_run(request))
    except Exception as exc:  # noqa: BLE001 - one mission's failure must not stop the batch
        return failure(str(request.out_dir), exc)


def settle_interrupted(out_dir: Path, *, existed_before: bool) -> MissionResult:
    """The result of a mission whose outcome never came back because the batch was stopped.

    A run folder that appeared whole in the meantime (a worker published it
    just before or after Ctrl-C) is ok, its figures read from ``summary.json``;
    anything else is interrupted, and what it left is removed.
    """
    if not existed_before and (out_dir / SUMMARY_FILE).exists():
        try:
            return MissionResult(Status.OK, "", str(out_dir), read_metrics(out_dir))
        except InputFileError:
            pass
    discard_unfinished(out_dir, existed_before=existed_before)
    return MissionResult(Status.INTERRUPTED, "stopped by Ctrl-C before it finished", str(out_dir))


def discard_unfinished(out_dir: Path, *, existed_before: bool) -> None:
    """Remove what an interrupted mission left of ``out_dir``: no half-written run stays.

    A worker killed mid-run leaves its hidden ``.NAME.partial-HOST-PID`` staging
    folder; one interrupted during export leaves ``out_dir`` holding just the
    log (:func:`usvplan.export.run.execute_run`). A finished run (its
    ``summary.json`` present) and a folder that was there before are kept.
    """
    for staging in out_dir.parent.glob(f".{out_dir.name}.partial-*"):
        shutil.rmtree(staging, ignore_errors=True)
    if not existed_before and out_dir.is_dir() and not (out_dir / SUMMARY_FILE).exists():
        shutil.rmtree(out_dir, ignore_errors=True)
