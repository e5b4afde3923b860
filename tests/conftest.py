"""Shared test helpers: run the CLI in-process and capture what a user sees."""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import pytest

from usvplan.cli.main import main

SHARED = Path(__file__).resolve().parents[2] / "shared"
REALTIME_MODULES = ("test_sail_", "test_export_upload", "test_cli_upload", "test_batch")
"""Modules whose tests sail boats in scaled wall time or start Dask clusters: ``realtime``."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark the wall-clock tests ``realtime`` (.ci/run keeps them off a busy machine)."""
    for item in items:
        if item.module is not None and item.module.__name__.startswith(REALTIME_MODULES):
            item.add_marker(pytest.mark.realtime)


@dataclass
class CliResult:
    code: int
    out: str
    err: str


@pytest.fixture
def run_cli(capsys: pytest.CaptureFixture[str]):
    """Call ``usvplan ARGS...`` in-process; return exit code, stdout and stderr."""

    def _run(*args: str) -> CliResult:
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse --help / usage errors
            code = int(exc.code or 0)
        captured = capsys.readouterr()
        return CliResult(code, captured.out, captured.err)

    return _run


def assert_one_line_error(result: CliResult, *needles: str) -> None:
    """A bad-input failure: exit 2, exactly one stderr line mentioning every needle."""
    assert result.code == 2, (result.code, result.err)
    lines = [ln for ln in result.err.splitlines() if ln.strip()]
    assert len(lines) == 1, result.err
    assert "Traceback" not in result.err
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


# CI runs the property tests derandomized, so a green run stays green; locally they explore.
from hypothesis import settings as _hypothesis_settings  # noqa: E402

_hypothesis_settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    _hypothesis_settings.load_profile("ci")
