"""Bad input is answered before the heavy libraries load (issue 12: start-up under 0.5 s)."""

import subprocess
import sys

import pytest

HEAVY = ("cv2", "pyproj", "numba", "scipy", "matplotlib", "mcap", "pymavlink", "distributed")

# main() on the given arguments in a fresh interpreter, then the heavy modules it loaded.
PROBE = f"""
import sys
from usvplan.cli.main import main
try:
    code = main(sys.argv[1:])
except SystemExit as stop:
    code = stop.code
print("probe:", code, *sorted(m for m in {HEAVY!r} if m in sys.modules))
"""


@pytest.mark.parametrize("argv", [
    ["--help"],
    ["ingest", "nofile.png"],
    ["plan", "nofile.txt"],
    ["plan", "--ants", "0"],
    ["plan", "--bogus"],
    ["simulate", "no-such-run"],
    ["check", "no-such-run"],
])  # fmt: skip
def test_bad_input_and_help_load_no_heavy_library(argv, tmp_path):
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)  # fmt: skip
    (probe,) = [line for line in done.stdout.splitlines() if line.startswith("probe:")]
    code, *loaded = probe.split()[1:]
    assert code in {"0", "2"}, done.stderr
    assert loaded == [], f"{argv}: {loaded}"


def test_a_plan_loads_only_the_libraries_its_stages_use(tmp_path):
    # a text grid has no CRS (no pyproj); figures are drawn by another process (no matplotlib),
    # and a grid without geo-reference writes no missions (no pymavlink)
    from usvplan.chart.bundled import bundled_map_path

    argv = ["plan", str(bundled_map_path("paper_20x20")), "--fleet", "single", "-q",
            "--out", str(tmp_path / "run")]  # fmt: skip
    done = subprocess.run([sys.executable, "-c", PROBE, *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=300)  # fmt: skip
    (probe,) = [line for line in done.stdout.splitlines() if line.startswith("probe:")]
    code, *loaded = probe.split()[1:]
    assert code == "0", done.stderr
    assert loaded == ["cv2", "mcap", "numba", "scipy"]
