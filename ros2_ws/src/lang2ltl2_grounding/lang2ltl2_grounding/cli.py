"""The ``lang2ltl2`` command (ROS-free): the same cores as the nodes, for people and scripts.

    lang2ltl2 ground "COMMAND" --map DIR [--json] [--start WAYPOINT]
    lang2ltl2 translate "LIFTED COMMAND" [--json] | --batch FILE
    lang2ltl2 plan --map DIR --ltl FORMULA [--start WAYPOINT] [--json] [--png OUT]
    lang2ltl2 map build|validate|info|render ...
    lang2ltl2 lt train|eval ...

Each package registers its own subcommands (``register(subparsers)``); this module only
dispatches and implements ``ground``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import asdict
from pathlib import Path

__all__ = ["build_parser", "main"]


def _register_ground(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "ground", help="ground a natural-language command in a map (SRER, LT, REG, SPG)",
        description="Ground a navigation command into LTL over the map's landmarks.")
    parser.add_argument("command", help="the command, e.g. 'go to the bakery, then the bank'")
    parser.add_argument("--map", type=Path, default=None,
                        help="map folder (default: the bundled boston map)")
    parser.add_argument("--start", default=None,
                        help="waypoint id of the robot (default: the map's first waypoint)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--top-k", type=int, default=10, help="candidates per phrase")
    parser.set_defaults(func=_run_ground)


def _run_ground(args: argparse.Namespace) -> int:
    from semantic_map.core.errors import MapError
    from semantic_map.core.paths import bundled_map_path
    from semantic_map.core.storage import load_map

    from lang2ltl2_grounding.core.errors import GroundingError
    from lang2ltl2_grounding.core.factory import build_pipeline

    try:
        semantic_map = load_map(args.map or bundled_map_path())
    except MapError as error:
        print(f"lang2ltl2 ground: {error}", file=sys.stderr)
        return 2
    start = args.start or next(iter(semantic_map.waypoints))
    if start not in semantic_map.waypoints:
        print(f"lang2ltl2 ground: --start {start!r} is not a waypoint of map "
              f"{semantic_map.name!r}", file=sys.stderr)
        return 2
    waypoint = semantic_map.waypoints[start]
    pipeline = build_pipeline(semantic_map, top_k=args.top_k)
    try:
        result = pipeline.ground(args.command, robot_xy=(waypoint.x, waypoint.y))
    except GroundingError as error:
        if args.json:
            print(json.dumps({"success": False, "error": str(error), "command": args.command}))
        else:
            print(f"lang2ltl2 ground: {error}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps({"success": True, "error": "", **asdict(result)}))
        return 0
    print(f"command:        {result.command}")
    print(f"lifted command: {result.lifted_command}")
    print(f"lifted LTL:     {result.lifted_ltl}")
    print(f"grounded LTL:   {result.ltl}")
    for grounding in result.groundings:
        print(f"  {grounding.symbol} = {grounding.expression!r} -> {grounding.landmark_id} "
              f"(score {grounding.score:.3f})")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return the parser with every package's subcommands registered."""
    from apmdp_planner import cli as planner_cli
    from semantic_map import cli as map_cli

    from lang2ltl2_grounding import lt_cli

    parser = argparse.ArgumentParser(
        prog="lang2ltl2", description="Lang2LTL-2: language grounding to LTL, ROS-free tools.")
    subparsers = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    _register_ground(subparsers)
    lt_cli.register(subparsers)
    planner_cli.register(subparsers)
    map_cli.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``lang2ltl2``."""
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
