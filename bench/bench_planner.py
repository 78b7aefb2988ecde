#!/usr/bin/env python3
"""Benchmark of apmdp_planner's plan_task (not a test): time against graph and formula size.

For each generated street grid (default 175, 1,000 and 10,000 waypoints, 10 landmarks) and each
row of pattern_templates.csv (15 patterns, 1 to 5 propositions, symbols replaced by landmark
ids), it plans from several start waypoints and prints p50/p95 in milliseconds, then the peak
memory of planning on the largest grid. Automata are cached per formula (as in the nodes): one
untimed warm-up call per formula translates it; the table times planning proper (product build
and search, including the diagnosis of refusals).

    source env.sh && python bench/bench_planner.py
    python bench/bench_planner.py --sizes 175 1000 --repeats 5      # quicker
"""

from __future__ import annotations

import argparse
import csv
import random
import re
import resource
import statistics
import sys
import time
import tracemalloc
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "ros2_ws" / "src" / "apmdp_planner"))

from apmdp_planner.core.planner import plan_task  # noqa: E402
from apmdp_planner.core.street_grid import street_grid  # noqa: E402

#: The repository's copy of the Lang2LTL data (data/lang2ltl, with its attribution).
TEMPLATES = ROOT / "data" / "lang2ltl" / "pattern_templates.csv"


def ground(lifted: str, mapping: dict[str, str]) -> str:
    """Replace the lifted symbols a b c d h by landmark ids."""
    return re.sub(r"\b([abcdh])\b", lambda match: mapping[match.group(1)], lifted)


def percentile(values: list[float], share: float) -> float:
    """Return the nearest-rank percentile of values (share in 0..1)."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, max(0, round(share * len(ordered) + 0.5) - 1))]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[175, 1000, 10000])
    parser.add_argument("--repeats", type=int, default=0,
                        help="timed plans per formula and size (default: 20 for small grids, "
                             "6 at 10,000 waypoints)")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    with TEMPLATES.open() as handle:
        rows = [(row["pattern_type"], int(row["nprops"]), row["ltl_infix"])
                for row in csv.DictReader(handle)]
    results: dict[tuple[str, int], dict[int, list[float]]] = {}
    feasible: dict[int, int] = {}
    build_ms: dict[int, float] = {}
    for size in args.sizes:
        started = time.perf_counter()
        graph = street_grid(size, landmark_count=10, seed=args.seed)
        build_ms[size] = (time.perf_counter() - started) * 1000
        landmarks = sorted(graph.propositions)
        mapping = dict(zip("abcdh", landmarks, strict=False))
        generator = random.Random(args.seed)
        repeats = args.repeats or (6 if size >= 5000 else 20)
        starts = [generator.choice(graph.ids) for _ in range(repeats)]
        feasible[size] = 0
        for pattern, props, lifted in rows:
            formula = ground(lifted, mapping)
            plan_task(formula, graph, starts[0])  # translate and cache the automaton
            times = []
            for start in starts:
                began = time.perf_counter()
                result = plan_task(formula, graph, start)
                times.append((time.perf_counter() - began) * 1000)
                feasible[size] += int(result.feasible)
            results.setdefault((pattern, props), {})[size] = times
        print(f"# grid {size}: {len(graph.ids)} waypoints, {len(graph.edges)} edges, built in "
              f"{build_ms[size]:.0f} ms; {feasible[size]} of {len(rows) * repeats} plans "
              "feasible", file=sys.stderr, flush=True)

    header = f"{'pattern':<28}{'props':>5}" + "".join(
        f"{f'{size} p50':>12}{f'{size} p95':>12}" for size in args.sizes)
    print("plan_task time in ms (warm automaton cache), by pattern and graph size")
    print(header)
    print("-" * len(header))
    for (pattern, props), by_size in results.items():
        cells = "".join(
            f"{percentile(by_size[s], 0.5):>12.2f}{percentile(by_size[s], 0.95):>12.2f}"
            for s in args.sizes)
        print(f"{pattern:<28}{props:>5}{cells}")
    print("-" * len(header))
    for size in args.sizes:
        every = [t for by_size in results.values() for t in by_size[size]]
        worst = max(results, key=lambda key: statistics.median(results[key][size]))
        print(f"all patterns, {size:>6} waypoints: p50 {percentile(every, 0.5):8.2f} ms, "
              f"p95 {percentile(every, 0.95):8.2f} ms, slowest pattern by p50: "
              f"{worst[0]} ({worst[1]} props) {statistics.median(results[worst][size]):.2f} ms")

    largest = max(args.sizes)
    graph = street_grid(largest, landmark_count=10, seed=args.seed)
    mapping = dict(zip("abcdh", sorted(graph.propositions), strict=False))
    tracemalloc.start()
    for _, _, lifted in rows:
        plan_task(ground(lifted, mapping), graph, graph.ids[0])
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"memory at {largest} waypoints: peak Python/numpy allocation while planning "
          f"{peak / 2**20:.1f} MiB; process peak RSS {rss_mib:.0f} MiB (includes Spot, "
          "numpy, scipy)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
