"""Write the paper-style text grids in charts/ with their start/goal sidecars.

The paper (Yang, Fu et al., LF-ACO) does not publish its maps; these are drawn
in its spirit from the text of sections 6.1-6.3 (sizes, start and goal points,
what each map tests). Run from the repository root:

    python scripts/make_paper_maps.py

Cells: '.' water (free), '@' land (obstacle); row 0 is the top row. Start and goal
are given as the paper does, in plane coordinates with unit cells
(x = col + 0.5, y = rows - row - 0.5), and as cells (row, col).
"""

from __future__ import annotations

import json
from pathlib import Path

CHARTS = Path(__file__).resolve().parents[1] / "charts"


def blank(rows: int, cols: int) -> list[list[str]]:
    return [["."] * cols for _ in range(rows)]


def block(grid: list[list[str]], r0: int, r1: int, c0: int, c1: int) -> None:
    """Fill rows r0..r1 and cols c0..c1 (inclusive) with land."""
    for r in range(r0, r1 + 1):
        for c in range(c0, c1 + 1):
            grid[r][c] = "@"


def xy_to_cell(x: float, y: float, rows: int) -> list[int]:
    return [int(rows - y - 0.5), int(x - 0.5)]


def map_20x20() -> list[list[str]]:
    """Table 3 example 1: a regular 20x20 map of block obstacles across the diagonal."""
    g = blank(20, 20)
    for r0, r1, c0, c1 in [
        (1, 2, 3, 4), (2, 3, 8, 10), (3, 4, 14, 15), (5, 6, 5, 6), (5, 5, 1, 2),
        (6, 7, 11, 13), (6, 7, 17, 18), (8, 8, 2, 4), (8, 9, 8, 9), (9, 10, 14, 16),
        (11, 12, 5, 7), (11, 12, 11, 12), (12, 12, 18, 18), (13, 14, 15, 17),
        (13, 13, 1, 2), (14, 15, 9, 11), (16, 16, 3, 5), (16, 17, 13, 14),
        (17, 17, 17, 18), (18, 18, 7, 8),
    ]:
        block(g, r0, r1, c0, c1)
    return g


def map_40x40() -> list[list[str]]:
    """Table 3 example 2: a 40x40 map with a giant U-shaped slot facing the start."""
    g = blank(40, 40)
    block(g, 27, 28, 8, 28)  # bottom of the U, across the start-goal line
    block(g, 8, 28, 27, 28)  # right arm
    block(g, 8, 9, 18, 28)  # top lip
    block(g, 18, 28, 8, 9)  # left lip: the mouth opens towards the start (top-left)
    for r0, r1, c0, c1 in [
        (2, 4, 13, 15), (12, 14, 32, 35), (20, 22, 33, 35), (31, 33, 3, 6),
        (33, 36, 15, 17), (31, 32, 22, 24), (36, 38, 33, 35), (14, 15, 2, 4),
    ]:
        block(g, r0, r1, c0, c1)
    return g


def formation_base() -> list[list[str]]:
    return blank(20, 20)


def formation_maps() -> dict[str, list[list[str]]]:
    """Table 4's four 20x20 formation maps (paper 6.2)."""
    open_map = formation_base()
    one = formation_base()
    block(one, 8, 10, 9, 11)  # on the leader's line from (1.5, 1.5) to (19.5, 19.5)
    followers = [row[:] for row in one]
    # single cells on the followers' diagonals (row + col = 18 and 20), off the leader's
    for r, c in [(14, 4), (13, 5), (5, 15), (4, 16), (15, 5), (6, 12)]:
        followers[r][c] = "@"
    narrow = formation_base()
    for r, c in [(14, 4), (13, 5), (15, 5), (4, 16), (5, 15)]:
        narrow[r][c] = "@"
    block(narrow, 9, 10, 0, 8)  # a wall across the map ...
    block(narrow, 9, 10, 10, 19)  # ... with a one-cell gap at column 9
    return {
        "formation_1_open": open_map,
        "formation_2_obstacle": one,
        "formation_3_follower_obstacles": followers,
        "formation_4_narrow": narrow,
    }


def map_10x10() -> list[list[str]]:
    """Table 5: a 10x10 map, a short narrow diagonal channel or a wide L-shaped detour."""
    rows = [
        "..........",
        "..........",
        "..........",
        "...@@@@...",
        "...@@@...@",
        "...@@...@@",
        "...@@..@@@",
        "...@..@@@@",
        "......@@@@",
        "...@@@@@@@",
    ]
    return [list(r) for r in rows]


def write(name: str, grid: list[list[str]], meta: dict[str, object]) -> None:
    rows = len(grid)
    text = "\n".join("".join(r) for r in grid) + "\n"
    (CHARTS / f"{name}.txt").write_text(text, encoding="utf-8")
    start_xy, goal_xy = meta["start_xy"], meta["goal_xy"]
    sidecar = {
        "name": name,
        **meta,
        "start_cell": xy_to_cell(*start_xy, rows),  # type: ignore[misc]
        "goal_cell": xy_to_cell(*goal_xy, rows),  # type: ignore[misc]
    }
    for cell_key in ("start_cell", "goal_cell"):
        r, c = sidecar[cell_key]  # type: ignore[misc]
        assert grid[r][c] == ".", (name, cell_key, r, c)
    (CHARTS / f"{name}.json").write_text(json.dumps(sidecar, indent=2) + "\n", encoding="utf-8")


def main() -> None:
    formation = {
        "paper": "section 6.2, Table 4 (three robots in a triangle)",
        "start_xy": [1.5, 1.5],
        "goal_xy": [19.5, 19.5],
        "followers_start_xy": [[0.5, 1.5], [1.5, 0.5]],
        "followers_goal_xy": [[18.5, 19.5], [19.5, 18.5]],
    }
    write("paper_20x20", map_20x20(), {
        "paper": "section 6.1 example 1, Table 3 map 1", "start_xy": [0.5, 19.5],
        "goal_xy": [19.5, 0.5]})
    write("paper_40x40", map_40x40(), {
        "paper": "section 6.1 example 2, Table 3 map 2 (U-shaped trap)",
        "start_xy": [5.5, 34.5], "goal_xy": [29.5, 5.5]})
    descriptions = {
        "formation_1_open": "map 1: no obstacles",
        "formation_2_obstacle": "map 2: one obstacle on the leader's line",
        "formation_3_follower_obstacles": "map 3: map 2 plus obstacles on the followers' paths",
        "formation_4_narrow": "map 4: a one-cell passage through a wall",
    }
    for name, grid in formation_maps().items():
        write(name, grid, {**formation, "description": descriptions[name]})
    write("paper_10x10", map_10x10(), {
        "paper": "section 6.3, Table 5 (special map: narrow diagonal channel vs L detour)",
        "start_xy": [1.5, 1.5], "goal_xy": [9.5, 9.5],
        "followers_start_xy": [[0.5, 1.5], [1.5, 0.5]],
        "followers_goal_xy": [[8.5, 9.5], [9.5, 8.5]]})


if __name__ == "__main__":
    main()
