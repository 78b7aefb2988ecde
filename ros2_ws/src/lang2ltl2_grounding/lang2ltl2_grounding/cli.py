"""The grounding package's commands of ``lang2ltl2`` (ROS-free): ``ground`` and ``translate``.

    lang2ltl2 ground "COMMAND" --map DIR [--json] [--start WAYPOINT]
    lang2ltl2 ground "COMMAND" --zenoh tcp/127.0.0.1:7447 [--json]   (a running graph's)
    lang2ltl2 translate "go to a and then b, and always avoid c" [--json] [--reading whole]
        [--backend embedded|remote --base-url URL --model NAME --api-key-env VAR]
    lang2ltl2 translate --batch FILE|-      one lifted command a line in; one JSON object a
                                            line out, in order, with lifted_ltl or error

The same cores as the nodes, for people and scripts. ``register(subparsers)`` adds both to the
``lang2ltl2`` command, whose dispatcher (with ``plan``, ``map`` and ``lt``) is
``lang2ltl2_eval.cli``; ``python -m lang2ltl2_grounding.cli`` runs these two alone.

Exit status of ``translate``: 0 success; 1 the (single) command could not be translated; 2 bad
usage, an unreadable batch file, or unusable model files. A batch run exits 0 once every line
has its answer line, whether that answer is a formula or an error.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import asdict
from pathlib import Path
from typing import Any

__all__ = ["build_parser", "main", "non_negative_int", "positive_int", "register", "whole_number"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``ground`` and ``translate`` commands to an argparse subparsers object."""
    _register_ground(subparsers)
    _register_translate(subparsers)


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
    parser.add_argument("--ambiguity-margin", type=float, default=None,
                        help="list the candidates scoring within this of a chosen landmark as "
                             "its alternatives (default: the grounding node's default)")
    parser.add_argument("--zenoh", metavar="ENDPOINT", default=None,
                        help="ground on a running graph over zenoh instead of locally, e.g. "
                             "tcp/127.0.0.1:7447 (its zenoh_bridge; no ROS needed here)")
    parser.add_argument("--zenoh-namespace", default="",
                        help="with --zenoh: the graph's namespace (lang2ltl2/NS/ground_command)")
    parser.set_defaults(func=_run_ground)


def _run_ground(args: argparse.Namespace) -> int:
    if args.zenoh:  # the ROS-free zenoh client lives in lang2ltl2_zenoh
        from lang2ltl2_zenoh.client import run_ground

        return run_ground(args)
    from semantic_map.core.errors import MapError
    from semantic_map.core.paths import bundled_map_path
    from semantic_map.core.storage import load_map

    from lang2ltl2_grounding.core.errors import GroundingError
    from lang2ltl2_grounding.core.factory import build_pipeline
    from lang2ltl2_grounding.core.pipeline import DEFAULT_AMBIGUITY_MARGIN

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
    margin = DEFAULT_AMBIGUITY_MARGIN if args.ambiguity_margin is None else args.ambiguity_margin
    try:
        pipeline = build_pipeline(semantic_map, top_k=args.top_k, ambiguity_margin=margin)
    except ValueError as error:
        print(f"lang2ltl2 ground: --ambiguity-margin: {error}", file=sys.stderr)
        return 2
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
        close = "".join(f", or {c.landmark_id} ({c.score:.3f})?" for c in grounding.alternatives)
        print(f"  {grounding.symbol} = {grounding.expression!r} -> {grounding.landmark_id} "
              f"(score {grounding.score:.3f}){close}")
    return 0


def _register_translate(subparsers: argparse._SubParsersAction) -> None:
    translate = subparsers.add_parser(
        "translate", help="translate a lifted command to lifted LTL (Spot infix)",
        description="Translate a lifted command (places replaced by a, b, c, d, h; or e, f, "
                    "g, x, y, z) to LTL.")
    translate.add_argument("lifted_command", nargs="?", default=None,
                           help="e.g. 'go to a and then b, and always avoid c'")
    translate.add_argument("--batch", metavar="FILE", default=None,
                           help="one lifted command a line ('-' for stdin); prints JSON lines")
    translate.add_argument("--json", action="store_true", help="print one JSON object")
    translate.add_argument("--backend", choices=("embedded", "remote"), default="embedded",
                           help="embedded model (default, offline) or a remote chat API")
    translate.add_argument("--base-url", default="", help="remote: API root, e.g. "
                           "http://127.0.0.1:8000/v1")
    translate.add_argument("--model", default="", help="remote: chat model name")
    translate.add_argument("--api-key-env", default="OPENAI_API_KEY",
                           help="remote: environment variable holding the API key")
    translate.add_argument("--timeout-s", type=float, default=30.0,
                           help="remote: timeout of one request in seconds")
    translate.add_argument("--model-dir", type=Path, default=None,
                           help="embedded: folder with lt_model.pt (default: the shipped one)")
    translate.add_argument("--min-confidence", type=float, default=None,
                           help="embedded: refuse translations below this mean token "
                                "probability (default 0.5)")
    translate.add_argument("--beam-size", type=positive_int, default=None,
                           help="embedded: beams of the constrained search (default 1: greedy)")
    translate.add_argument("--reading", default=None,
                           help="embedded: how much of a command is read apart: whole, "
                                "sentences or clauses (default; see 'lt eval --reading')")
    translate.set_defaults(func=_run_translate)


def _make_translator(args: argparse.Namespace) -> Any:
    from lang2ltl2_grounding.core.lt.translator import make_translator

    if args.backend == "remote":
        return make_translator("remote", base_url=args.base_url, model=args.model,
                               api_key_env=args.api_key_env, timeout_s=args.timeout_s)
    options: dict[str, Any] = {}
    if args.model_dir is not None:
        options["model_dir"] = args.model_dir
    if args.min_confidence is not None:
        options["min_confidence"] = args.min_confidence
    if args.beam_size is not None:
        options["beam_size"] = args.beam_size
    if args.reading is not None:
        options["reading"] = args.reading
    return make_translator("embedded", **options)


def whole_number(text: str, least: int) -> int:
    """Parse a whole number of at least ``least``; argparse.ArgumentTypeError otherwise."""
    try:
        value = int(text)
    except ValueError:
        value = least - 1
    if value < least:
        raise argparse.ArgumentTypeError(
            f"expected a whole number of at least {least}, got {text!r}")
    return value


def positive_int(text: str) -> int:
    """Parse a command-line whole number of at least 1 (an argparse ``type``)."""
    return whole_number(text, 1)


def non_negative_int(text: str) -> int:
    """Parse a command-line whole number of at least 0 (an argparse ``type``)."""
    return whole_number(text, 0)


def _answer(command: str, result: Any) -> dict[str, Any]:
    from lang2ltl2_grounding.core.types import Translation

    if isinstance(result, Translation):
        answer = {"lifted_command": command, "lifted_ltl": result.lifted_ltl,
                  "confidence": result.confidence}
        if result.parts:  # read in pieces: which
            answer["parts"] = list(result.parts)
        return answer
    return {"lifted_command": command, "error": str(result)}


def _run_translate(args: argparse.Namespace) -> int:
    from lang2ltl2_grounding.core.errors import GroundingError, TranslationError

    if (args.batch is None) == (args.lifted_command is None):
        print("lang2ltl2 translate: give either a lifted command or --batch FILE",
              file=sys.stderr)
        return 2
    lines: list[str] = []
    if args.batch is not None:
        try:
            if args.batch == "-":
                lines = sys.stdin.read().splitlines()
            else:
                lines = Path(args.batch).read_text(encoding="utf-8").splitlines()
        except (OSError, UnicodeDecodeError) as error:
            print(f"lang2ltl2 translate: cannot read --batch {args.batch}: {error}",
                  file=sys.stderr)
            return 2
    try:
        translator = _make_translator(args)
    except (GroundingError, ValueError) as error:  # ValueError: an unknown --reading
        print(f"lang2ltl2 translate: {error}", file=sys.stderr)
        return 2
    if args.batch is not None:
        results = translator.translate_batch(lines)
        for command, result in zip(lines, results, strict=True):
            sys.stdout.write(json.dumps(_answer(command, result)) + "\n")
        sys.stdout.flush()
        return 0
    try:
        translation = translator.translate(args.lifted_command)
    except TranslationError as error:
        if args.json:
            print(json.dumps(_answer(args.lifted_command, error)))
        else:
            print(f"lang2ltl2 translate: {error}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(_answer(args.lifted_command, translation)))
    else:
        print(translation.lifted_ltl)
    return 0


def build_parser() -> argparse.ArgumentParser:
    """Return a parser with only the grounding commands (for ``python -m``)."""
    parser = argparse.ArgumentParser(prog="lang2ltl2",
                                     description="Lang2LTL-2 grounding and lifted translation.")
    subparsers = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    register(subparsers)
    return parser


def run(parser: argparse.ArgumentParser, argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run the chosen subcommand offline; return its exit code.

    The one runner of the ``lang2ltl2`` command lines (this module's and the umbrella
    dispatcher's in lang2ltl2_eval): models load offline, a closed pipe or Ctrl-C ends quietly.
    """
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:
        return 0
    except KeyboardInterrupt:
        return 130


def main(argv: list[str] | None = None) -> int:
    """Run ``python -m lang2ltl2_grounding.cli ground|translate ...``."""
    return run(build_parser(), argv)


if __name__ == "__main__":
    raise SystemExit(main())
