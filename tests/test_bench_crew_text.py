"""How the crew bench names single-file stretches."""

from types import SimpleNamespace

from usvplan.bench.crew import _stretches


def _plan(spans):
    waypoints = [SimpleNamespace(t_s=t, xy=SimpleNamespace(x_m=10.0 * t)) for t in range(11)]
    return SimpleNamespace(parameters={"resolved": {"single_file_s": {"f2": spans}}},
                           tracks=[SimpleNamespace(waypoints=waypoints)])  # fmt: skip


def test_a_stretch_is_a_range_and_a_one_station_dip_a_place():
    assert _stretches(_plan([[1.0, 4.0], [3.5, 3.5]])) == "f2 x 10-40 m; f2 at x 35 m"
