#!/usr/bin/env python3
"""Draw docs/zenoh_fleet.png: two robots, one grounding server, joined only through zenoh.

source env.sh && python ros2_ws/src/lang2ltl2_zenoh/tools/draw_topology.py [--out FILE]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

ROOT = Path(__file__).resolve().parents[4]


def _box(axes, x, y, width, height, title, lines, colour):
    axes.add_patch(FancyBboxPatch((x, y), width, height, boxstyle="round,pad=0.02",
                                  facecolor=colour, edgecolor="#333333", linewidth=1.2))
    axes.text(x + width / 2, y + height - 0.25, title, ha="center", va="top", fontsize=10.5,
              weight="bold")
    axes.text(x + width / 2, y + height - 0.75, "\n".join(lines), ha="center", va="top",
              fontsize=8.2, family="monospace", linespacing=1.35)


def _arrow(axes, start, end, label, offset=(0.0, 0.0)):
    axes.add_patch(FancyArrowPatch(start, end, arrowstyle="<|-|>", mutation_scale=14,
                                   linewidth=1.4, color="#1f5fa8"))
    middle = ((start[0] + end[0]) / 2 + offset[0], (start[1] + end[1]) / 2 + offset[1])
    axes.text(*middle, label, ha="center", va="center", fontsize=7.6, color="#1f5fa8",
              family="monospace", bbox={"facecolor": "white", "edgecolor": "none", "pad": 1})


def draw(out: Path) -> None:
    """Draw the fleet topology to ``out`` (PNG)."""
    figure, axes = plt.subplots(figsize=(11, 6.4))
    axes.set_xlim(0, 11)
    axes.set_ylim(0, 6.4)
    axes.axis("off")
    _box(axes, 3.2, 3.6, 4.6, 2.6, "grounding server  (ROS domain C)",
         ["map_server  srer  lt  reg  spg", "grounding  (/ground_command)",
          "zenoh_bridge: listen tcp/127.0.0.1:7447", "queryable lang2ltl2/ground_command"],
         "#fde9c8")
    _box(axes, 0.2, 0.2, 4.4, 2.4, "robot 1  (ROS domain A, /robot1)",
         ["map_server  planner  sim_base", "zenoh_bridge (zenoh_robot.yaml)",
          "connect tcp/127.0.0.1:7447", "grounds /robot1/nl_command over zenoh"], "#d9ecd0")
    _box(axes, 6.4, 0.2, 4.4, 2.4, "robot 2  (ROS domain B, /robot2)",
         ["map_server  planner  sim_base", "zenoh_bridge (zenoh_robot.yaml)",
          "connect tcp/127.0.0.1:7447", "grounds /robot2/nl_command over zenoh"], "#d9ecd0")
    _arrow(axes, (2.4, 2.65), (4.2, 3.55),
           "get lang2ltl2/ground_command\nput lang2ltl2/robot1/{grounded_ltl,\n"
           "plan,task_status}  (CDR)", offset=(-1.15, 0.05))
    _arrow(axes, (8.6, 2.65), (6.8, 3.55),
           "get lang2ltl2/ground_command\nput lang2ltl2/robot2/{grounded_ltl,\n"
           "plan,task_status}  (CDR)", offset=(1.15, 0.05))
    axes.text(5.5, 1.45, "no DDS between domains:\nonly zenoh over 127.0.0.1 TCP,\n"
              "scouting off", ha="center", va="center", fontsize=8.5, style="italic")
    axes.text(9.0, 5.2, "operator / fleet manager\n(zenoh client, no ROS):\n"
              "lang2ltl2 ground --zenoh ...\nput lang2ltl2/robot1/nl_command", ha="center",
              va="center", fontsize=8, family="monospace",
              bbox={"facecolor": "#eeeeee", "edgecolor": "#999999", "boxstyle": "round"})
    axes.add_patch(FancyArrowPatch((7.85, 5.2), (8.15, 5.2), arrowstyle="<|-",
                                   mutation_scale=12, color="#1f5fa8"))
    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    plt.close(figure)


def main() -> int:
    """Parse --out and draw."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "zenoh_fleet.png")
    args = parser.parse_args()
    draw(args.out)
    print(args.out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
