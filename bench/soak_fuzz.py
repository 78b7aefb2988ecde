#!/usr/bin/env python3
"""Fuzz soak of the grounding (not a test; test/test_soak_fuzz.py runs a bounded one).

Generates odd inputs in classes and sends each through the core pipeline
(``GroundingPipeline.ground``, the orchestration of ``lang2ltl2 ground`` and the grounding
node) and, with ``--ros``, through ``/ground_command`` of a running graph
(``tools/launch_graph.py``, loopback only). Per class it prints: inputs, accepted, refused,
refusals without a reason, crashes (an exception that is no GroundingError, or no answer over
ROS), hangs (an answer slower than ``--hang-s``, 10 s) and the slowest answer.

Classes (``CLASSES``); the first four are purely random and must never be accepted
(``RANDOM_CLASSES``):

- ``unicode``: random code points of every plane;
- ``symbols``: runs of ASCII punctuation and symbols;
- ``soup``: word soup of temporal, relation and filler words, without a verb or a place;
- ``soup_place``: the same with the map's landmark names in it, and no verb;
- ``soup_verb``: word soup with a verb and no place;
- ``soup_verb_place``: word soup with a verb and places (may read as a task);
- ``yaml``: YAML- and JSON-like text around words and places;
- ``control``: words and places with control characters in them;
- ``many_places``: a real command naming six to nine places (more than the five the
  translator reads);
- ``unknown_relation``: a real command with a made-up spatial relation;
- ``overlong``: over the length limits (characters or words).

Over ROS, one real command is answered first and timed apart (the nodes load some models on
their first request); the soak's inputs follow. Hangs are wall-clock times: on a loaded
machine a slow answer can be the machine's, so compare with the core run's times.

Targets (exit status 1 when one is missed): 0 crashes, 0 hangs, every refusal with a reason,
0 accepted inputs of the random classes.

    source env.sh && export ROS_DOMAIN_ID=153
    python bench/soak_fuzz.py                       # 10,000 inputs, core pipeline
    python bench/soak_fuzz.py --count 2000 --ros    # and through /ground_command
"""

from __future__ import annotations

import argparse
import os
import random
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]

CLASSES: tuple[str, ...] = (
    "unicode", "symbols", "soup", "soup_place", "soup_verb", "soup_verb_place", "yaml",
    "control", "many_places", "unknown_relation", "overlong")
#: Classes no input of which may be accepted as a task.
RANDOM_CLASSES: tuple[str, ...] = ("unicode", "symbols", "soup", "soup_place")
#: Words of no verb: temporal words, counts, relations, fillers (the soups' vocabulary).
SOUP_WORDS = (
    "once always then twice never eventually before after near north south east west left "
    "right of the a most least every until and or not three each first finally forever again "
    "only exactly quickly between behind opposite beside very maybe perhaps soon later later "
    "while whenever within without above below all some any other more less").split()
VERBS = ("go to", "visit", "reach", "avoid", "navigate to", "head to", "stop at", "walk past")
RELATIONS_MADE_UP = ("diagonally under", "frobnicated to", "upstream of", "inside the shadow of",
                     "two doors past", "kitty-corner from")
SYMBOLS = "!\"#$%&'()*+,-./:;<=>?@[\\]^_`{|}~"


@dataclass
class ClassStats:
    """What one class's inputs got."""

    inputs: int = 0
    accepted: int = 0
    refused: int = 0
    refused_without_reason: int = 0
    crashes: int = 0
    hangs: int = 0
    slowest_s: float = 0.0
    examples: dict[str, list[str]] = field(default_factory=dict)

    def note(self, kind: str, text: str, limit: int = 3) -> None:
        """Keep a few examples of each outcome."""
        kept = self.examples.setdefault(kind, [])
        if len(kept) < limit:
            kept.append(text)


def _random_unicode(rng: random.Random) -> str:
    characters = []
    for _ in range(rng.randint(1, 60)):
        plane = rng.choice((0x7F, 0x7FF, 0xFFFF, 0x10FFFF))
        code = rng.randint(0, plane)
        if 0xD800 <= code <= 0xDFFF:  # surrogates are no text
            code = 0x20
        characters.append(chr(code))
    return "".join(characters)


def _words(rng: random.Random, vocabulary: list[str], low: int, high: int) -> list[str]:
    return [rng.choice(vocabulary) for _ in range(rng.randint(low, high))]


def generate(kind: str, rng: random.Random, places: list[str]) -> str:
    """Return one input of class ``kind`` (see the module docstring)."""
    if kind == "unicode":
        return _random_unicode(rng)
    if kind == "symbols":
        return "".join(rng.choice(SYMBOLS + " ") for _ in range(rng.randint(1, 40)))
    if kind in ("soup", "soup_place", "soup_verb", "soup_verb_place"):
        words = _words(rng, SOUP_WORDS, 1, 12)
        if kind in ("soup_place", "soup_verb_place"):
            for _ in range(rng.randint(1, 3)):
                words.insert(rng.randint(0, len(words)), rng.choice(places))
        if kind in ("soup_verb", "soup_verb_place"):
            words.insert(rng.randint(0, len(words)), rng.choice(VERBS))
        return " ".join(words)
    if kind == "yaml":
        key = rng.choice(("command", "data", "goal", "- task", "'nav'", "{x"))
        body = " ".join(_words(rng, [*SOUP_WORDS, *places, ":", "\\", '"', "{", "}", "[", "]",
                                     "-", "\\n", "|", ">", "#"], 1, 12))
        return rng.choice(("{%s: %s}", "%s: %s", "%s:\n  - %s", "[%s, %s]", '{"%s": "%s"}')) % (
            key, body)
    if kind == "control":
        text = list(f"go to {rng.choice(places)} " + " ".join(_words(rng, SOUP_WORDS, 0, 4)))
        for _ in range(rng.randint(1, 6)):
            text.insert(rng.randint(0, len(text)), chr(rng.choice(
                [*range(0, 32), 127, 0x85, 0x200B, 0x200E, 0x202E, 0xFEFF])))
        return "".join(text)
    if kind == "many_places":
        chosen = [rng.choice(places) for _ in range(rng.randint(6, 9))]
        return "go to " + ", then ".join(chosen)
    if kind == "unknown_relation":
        first, second = rng.choice(places), rng.choice(places)
        return f"go to the cafe {rng.choice(RELATIONS_MADE_UP)} {first}, then visit {second}"
    if kind == "overlong":
        if rng.random() < 0.5:
            return "go to " + " and ".join(rng.choice(places) for _ in range(400))
        return "visit " + " ".join(_words(rng, SOUP_WORDS, 130, 300)) + " " + rng.choice(places)
    raise ValueError(f"unknown class {kind!r}; use one of {', '.join(CLASSES)}")


def inputs(count: int, seed: int, places: list[str], classes: tuple[str, ...] = CLASSES
           ) -> Iterator[tuple[str, str]]:
    """Yield ``count`` (class, input) pairs, the classes in turn, from a seeded generator."""
    rng = random.Random(seed)
    for index in range(count):
        kind = classes[index % len(classes)]
        yield kind, generate(kind, rng, places)


class _Hang(Exception):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Hang


def core_answer(pipeline: Any, robot_xy: tuple[float, float], hang_s: float
                ) -> Callable[[str], tuple[str, str]]:
    """Return a function grounding one input in-process: (outcome, reason or formula).

    Outcomes: accepted, refused (a GroundingError, its sentence the reason), crash (any other
    exception), hang (no answer within ``hang_s``: an interval timer interrupts the call).
    """
    from lang2ltl2_grounding.core.errors import GroundingError

    def answer(text: str) -> tuple[str, str]:
        previous = signal.signal(signal.SIGALRM, _alarm)
        signal.setitimer(signal.ITIMER_REAL, hang_s)
        try:
            result = pipeline.ground(text, robot_xy)
        except _Hang:
            return "hang", ""
        except GroundingError as error:
            return "refused", str(error)
        except Exception as error:  # noqa: BLE001 - a crash is what the soak looks for
            return "crash", f"{type(error).__name__}: {error}"
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
        return "accepted", result.ltl
    return answer


def ros_answer(client: Any) -> Callable[[str], tuple[str, str]]:
    """Return a function calling /ground_command once: (outcome, reason or formula)."""
    def answer(text: str) -> tuple[str, str]:
        _, success, detail = client.call(text)
        if detail == "no answer":
            return "crash", "no answer from /ground_command"
        return ("accepted", detail) if success else ("refused", detail)
    return answer


def soak(answer: Callable[[str], tuple[str, str]], items: Iterator[tuple[str, str]],
         hang_s: float) -> dict[str, ClassStats]:
    """Send every input, return the stats per class."""
    stats: dict[str, ClassStats] = {}
    for kind, text in items:
        entry = stats.setdefault(kind, ClassStats())
        started = time.perf_counter()
        outcome, detail = answer(text)
        elapsed = time.perf_counter() - started
        entry.inputs += 1
        entry.slowest_s = max(entry.slowest_s, elapsed)
        if outcome == "accepted":
            entry.accepted += 1
            entry.note("accepted", f"{text[:80]!r} -> {detail[:80]}")
        elif outcome == "refused":
            entry.refused += 1
            if not detail.strip():
                entry.refused_without_reason += 1
                entry.note("no reason", repr(text[:80]))
        elif outcome == "crash":
            entry.crashes += 1
            entry.note("crash", f"{text[:80]!r}: {detail[:200]}")
        if outcome == "hang" or elapsed > hang_s:
            entry.hangs += 1
            entry.note("hang", f"{text[:80]!r} ({elapsed:.1f} s)")
    return stats


def table(stats: dict[str, ClassStats], title: str) -> str:
    """Return the per-class table (markdown)."""
    lines = [f"### {title}", "",
             "| class | inputs | accepted | refused | no reason | crashes | hangs | slowest s |",
             "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |"]
    total = ClassStats()
    for kind in CLASSES:
        if kind not in stats:
            continue
        entry = stats[kind]
        marker = " (random)" if kind in RANDOM_CLASSES else ""
        lines.append(f"| {kind}{marker} | {entry.inputs} | {entry.accepted} | {entry.refused} | "
                     f"{entry.refused_without_reason} | {entry.crashes} | {entry.hangs} | "
                     f"{entry.slowest_s:.2f} |")
        for name in ("inputs", "accepted", "refused", "refused_without_reason", "crashes",
                     "hangs"):
            setattr(total, name, getattr(total, name) + getattr(entry, name))
        total.slowest_s = max(total.slowest_s, entry.slowest_s)
    lines.append(f"| all | {total.inputs} | {total.accepted} | {total.refused} | "
                 f"{total.refused_without_reason} | {total.crashes} | {total.hangs} | "
                 f"{total.slowest_s:.2f} |")
    return "\n".join(lines)


def misses(stats: dict[str, ClassStats]) -> list[str]:
    """Return a sentence for each target missed (empty when all are met)."""
    found = []
    for kind, entry in stats.items():
        for name, example in (("crashes", "crash"), ("hangs", "hang"),
                              ("refused_without_reason", "no reason")):
            if getattr(entry, name):
                found.append(f"{kind}: {getattr(entry, name)} {name.replace('_', ' ')}, e.g. "
                             f"{entry.examples.get(example, [])}")
        if kind in RANDOM_CLASSES and entry.accepted:
            found.append(f"{kind}: {entry.accepted} accepted, e.g. {entry.examples['accepted']}")
    return found


def map_places(semantic_map: Any) -> list[str]:
    """Return the names of the map's landmarks (the id where a landmark has no name), sorted."""
    return sorted({landmark.name or landmark_id
                   for landmark_id, landmark in semantic_map.landmarks.items()})


def main(argv: list[str] | None = None) -> int:
    """Run the soak; print the tables and the targets missed."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--count", type=int, default=10_000, help="inputs (default 10000)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--map", type=Path, default=None, help="map folder (default: boston)")
    parser.add_argument("--hang-s", type=float, default=10.0,
                        help="an answer slower than this is a hang (default 10)")
    parser.add_argument("--ros", action="store_true",
                        help="also through /ground_command of a graph started here")
    parser.add_argument("--ros-count", type=int, default=None,
                        help="inputs over ROS (default: --count)")
    parser.add_argument("--no-core", action="store_true", help="skip the core pipeline")
    args = parser.parse_args(argv)

    from semantic_map.core.paths import bundled_map_path
    from semantic_map.core.storage import load_map

    map_dir = args.map or bundled_map_path()
    semantic_map = load_map(map_dir)
    places = map_places(semantic_map)
    results: list[tuple[str, dict[str, ClassStats]]] = []
    if not args.no_core:
        from lang2ltl2_grounding.core.factory import build_pipeline

        waypoint = next(iter(semantic_map.waypoints.values()))
        pipeline = build_pipeline(semantic_map)
        answer = core_answer(pipeline, (waypoint.x, waypoint.y), args.hang_s)
        started = time.monotonic()
        stats = soak(answer, inputs(args.count, args.seed, places), args.hang_s)
        results.append((f"core pipeline, map {semantic_map.name}, {args.count} inputs, "
                        f"{time.monotonic() - started:.0f} s", stats))
    if args.ros:
        results.append(_ros_soak(map_dir, semantic_map.name, places, args))
    failed: list[str] = []
    for title, stats in results:
        print(table(stats, title))
        print()
        for entry_kind, entry in stats.items():
            for outcome, examples in entry.examples.items():
                print(f"  {entry_kind} {outcome}: {examples}")
        failed += [f"{title}: {miss}" for miss in misses(stats)]
    if failed:
        print("targets missed:\n  " + "\n  ".join(failed))
        return 1
    print("targets met: 0 crashes, 0 hangs, every refusal with a reason, 0 accepted inputs of "
          f"the random classes ({', '.join(RANDOM_CLASSES)})")
    return 0


def _ros_soak(map_dir: Path, map_name: str, places: list[str], args: argparse.Namespace
              ) -> tuple[str, dict[str, ClassStats]]:
    for name in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "FASTRTPS_DEFAULT_PROFILES_FILE",
                 "ROS_DOMAIN_ID"):
        if not os.environ.get(name):
            raise SystemExit(f"{name} is not set; run 'source env.sh' and export ROS_DOMAIN_ID")
    if os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] != "LOCALHOST":
        raise SystemExit("ROS_AUTOMATIC_DISCOVERY_RANGE must be LOCALHOST (loopback only)")
    sys.path.insert(0, str(ROOT / "bench"))
    from bench_ros_grounding import Client, start_graph, stop_graph

    count = args.ros_count if args.ros_count is not None else args.count
    graph = start_graph(map_dir, Path(tempfile.mkdtemp(prefix="soak_fuzz_")), [])
    try:
        client = Client("soak_fuzz")
        client.wait()
        try:
            # The graph's first answer loads what its nodes load lazily: timed apart, not soaked.
            first_ms, _, _ = client.call(f"go to {places[0]}")
            started = time.monotonic()
            stats = soak(ros_answer(client), inputs(count, args.seed, places), args.hang_s)
        finally:
            client.close()
    finally:
        stop_graph(graph)
    return (f"/ground_command, map {map_name}, {count} inputs, "
            f"{time.monotonic() - started:.0f} s (after a first answer in {first_ms / 1e3:.1f} s)",
            stats)


if __name__ == "__main__":
    raise SystemExit(main())
