"""Benchmarks behind ``usvplan bench``: our planners against baselines and the paper."""

PAPER_MAPS: tuple[str, ...] = ("paper_20x20", "paper_40x40")
"""The bundled Table 3 maps."""
MOVINGAI_MAPS: tuple[str, ...] = ("arena", "Berlin_0_256", "maze512-32-9")
"""The bundled Moving AI maps (charts/movingai/)."""
