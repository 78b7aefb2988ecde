"""``lang2ltl2 eval``: Table 1 of the paper, its figures and the failure files, from the shell.

    lang2ltl2 eval [--cities city1,city2,...] [--seeds N] [--limit N] [--json FILE]
                   [--out DIR] [--handwritten] [--ablation | --no-ablation]
                   [--backend embedded|remote --base-url URL --model NAME
                    --embedding-model NAME --api-key-env VAR --timeout-s S]
                   [--results FILE | --no-write-results] [--map-cache DIR] [--no-progress]

Prints Table 1 (Markdown) and writes it into ``docs/results.md`` between its markers, the
figures and one failure file per map into ``--out``, and the summary into ``--json``. Exit
status: 0 done; 2 bad usage or an evaluation that cannot run (a map that does not build, no case
generator, unusable model files).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

from lang2ltl2_grounding.cli import non_negative_int, positive_int

from lang2ltl2_eval.spatial.maps import CITIES, DEFAULT_MAP_CACHE

__all__ = ["city_list", "default_results_path", "register"]


def city_list(text: str) -> tuple[str, ...]:
    """Parse ``--cities``: comma-separated names of CITIES (an argparse ``type``)."""
    names = tuple(dict.fromkeys(part.strip() for part in text.split(",") if part.strip()))
    unknown = [name for name in names if name not in CITIES]
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"unknown city {', '.join(repr(n) for n in unknown) or repr(text)}; choose from "
            f"{','.join(CITIES)} (comma-separated)")
    return names


def _repository_root() -> Path:
    root = os.environ.get("LANG2LTL2_ROOT")
    if root and Path(root).is_dir():
        return Path(root)
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "ros2_ws").is_dir() and (parent / "docs").is_dir():
            return parent
    return Path.cwd()


def default_results_path() -> Path:
    """Return ``docs/results.md`` of the repository (``$LANG2LTL2_ROOT`` or the source tree)."""
    return _repository_root() / "docs" / "results.md"


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``eval`` command to an argparse subparsers object."""
    parser = subparsers.add_parser(
        "eval", help="Table 1: score SRER, REG, SPG, LT and the full system per map",
        description="Score every stage of the grounding on generated cases per map and seed "
                    "(in-process, no ROS); print Table 1 and write it into docs/results.md, "
                    "with the figures and failure files in --out.")
    parser.add_argument("--cities", type=city_list, default=CITIES, metavar="LIST",
                        help=f"comma-separated maps (default: all seven, {','.join(CITIES)})")
    parser.add_argument("--seeds", type=positive_int, default=5, metavar="N",
                        help="seeds 0..N-1 of the case generator (default 5)")
    parser.add_argument("--first-seed", type=non_negative_int, default=0, metavar="S",
                        help="start the seeds at S (S..S+N-1; default 0): a development run "
                             "on other seeds than Table 1's 0-4 leaves the table's cases unread")
    parser.add_argument("--limit", type=positive_int, default=None, metavar="N",
                        help="cases per map and seed (default: all the generator makes)")
    parser.add_argument("--json", type=Path, default=None, metavar="FILE",
                        help="write the summary (per map and overall, every metric) here")
    parser.add_argument("--out", type=Path, default=Path("eval_results"), metavar="DIR",
                        help="figures and failure files (default: eval_results/)")
    parser.add_argument("--handwritten", action="store_true",
                        help="also score lang2ltl2_eval/spatial/data/handwritten/*.jsonl, "
                             "reported apart")
    parser.add_argument("--handwritten-dir", type=Path, default=None, metavar="DIR",
                        help="score the hand-written files of DIR instead (implies "
                             "--handwritten); the development set, written apart from the "
                             "test set by other authors for other maps, is "
                             "lang2ltl2_eval/spatial/data/handwritten_dev")
    parser.add_argument("--ablation", action=argparse.BooleanOptionalAction, default=None,
                        help="re-run REG and the full system per landmark-text variant "
                             "(default: on, off with --limit)")
    parser.add_argument("--backend", choices=("embedded", "remote"), default="embedded",
                        help="embedded models (default, offline) or an OpenAI-compatible API "
                             "for SRER, LT and the embeddings")
    parser.add_argument("--base-url", default="",
                        help="remote: API root, e.g. http://127.0.0.1:8000/v1")
    parser.add_argument("--model", default="", help="remote: chat model name")
    parser.add_argument("--embedding-model", default="",
                        help="remote: embedding model name (default: --model)")
    parser.add_argument("--api-key-env", default="OPENAI_API_KEY",
                        help="remote: environment variable holding the API key")
    parser.add_argument("--timeout-s", type=float, default=30.0,
                        help="remote: timeout of one request in seconds")
    results = parser.add_mutually_exclusive_group()
    results.add_argument("--results", type=Path, default=None, metavar="FILE",
                         help="the Markdown file Table 1 goes into (default: docs/results.md)")
    results.add_argument("--no-write-results", action="store_true",
                         help="print Table 1 but write no results file (test runs)")
    parser.add_argument("--map-cache", default=DEFAULT_MAP_CACHE, metavar="DIR",
                        help=f"built maps are kept here (default {DEFAULT_MAP_CACHE})")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-spatial-search", action="store_true",
                        help="SPG on REG's text top-k only (the system before issue 23's "
                             "spatial search), to compare")
    parser.add_argument("--no-gazetteer", action="store_true",
                        help="SRER without the map's landmark names (the tagger alone, as "
                             "before the gazetteer), to compare")
    parser.set_defaults(func=_run)


def _command_line(args: argparse.Namespace) -> str:
    """Return the command line that reproduces the run (defaults left out)."""
    words = ["lang2ltl2", "eval"]
    if tuple(args.cities) != CITIES:
        words += ["--cities", ",".join(args.cities)]
    if args.seeds != 5:
        words += ["--seeds", str(args.seeds)]
    if args.first_seed:
        words += ["--first-seed", str(args.first_seed)]
    if args.limit is not None:
        words += ["--limit", str(args.limit)]
    if args.handwritten_dir is not None:
        words += ["--handwritten-dir", str(args.handwritten_dir)]
    elif args.handwritten:
        words.append("--handwritten")
    if args.no_spatial_search:
        words.append("--no-spatial-search")
    if args.no_gazetteer:
        words.append("--no-gazetteer")
    if args.ablation is not None:
        words.append("--ablation" if args.ablation else "--no-ablation")
    if args.backend != "embedded":
        words += ["--backend", args.backend, "--base-url", args.base_url, "--model", args.model]
    return shlex.join(words)


def _commit() -> str:
    try:
        result = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, timeout=10, cwd=_repository_root(), check=False)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return result.stdout.strip() or "unknown"


def _run(args: argparse.Namespace) -> int:
    from lang2ltl2_grounding.core.errors import GroundingError

    from lang2ltl2_eval.spatial import figures, report
    from lang2ltl2_eval.spatial.errors import EvaluationError
    from lang2ltl2_eval.spatial.harness import HANDWRITTEN_DIR, EvalSettings, run_evaluation

    if args.backend == "remote" and not (args.base_url and args.model):
        print("lang2ltl2 eval: --backend remote needs --base-url and --model", file=sys.stderr)
        return 2
    settings = EvalSettings(
        cities=tuple(args.cities), seeds=args.seeds, first_seed=args.first_seed,
        limit=args.limit, backend=args.backend,
        base_url=args.base_url, model=args.model, embedding_model=args.embedding_model,
        api_key_env=args.api_key_env, timeout_s=args.timeout_s,
        handwritten=args.handwritten or args.handwritten_dir is not None,
        ablation=args.ablation if args.ablation is not None else args.limit is None,
        map_cache=args.map_cache, spatial_search=not args.no_spatial_search,
        gazetteer=not args.no_gazetteer)

    def log(message: str) -> None:
        print(f"lang2ltl2 eval: {message}", file=sys.stderr)

    try:
        run = run_evaluation(settings, progress=not args.no_progress, log=log,
                             handwritten_dir=args.handwritten_dir or HANDWRITTEN_DIR)
    except (EvaluationError, GroundingError) as error:
        print(f"lang2ltl2 eval: {error}", file=sys.stderr)
        return 2
    summary = report.summary_json(run)
    command = _command_line(args)
    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    table = report.table1_markdown(summary, command, date, _commit())
    print(table, end="")
    out: Path = args.out
    written = report.write_failure_files(out, run.cases, run.outcomes)
    if run.handwritten:
        written += report.write_failure_files(out, run.handwritten_cases, run.handwritten,
                                              prefix="failures_handwritten")
    written += figures.write_figures(run.outcomes, summary["ablation"], out)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps(summary, indent=1, ensure_ascii=False) + "\n",
                             encoding="utf-8")
        written.append(args.json)
    if not args.no_write_results:
        path = args.results or default_results_path()
        report.write_results(path, table)
        written.append(path)
    if settings.handwritten and not run.handwritten:
        print(f"\n{run.handwritten_note}")
    print(f"\nwrote {', '.join(str(p) for p in written)}")
    return 0
