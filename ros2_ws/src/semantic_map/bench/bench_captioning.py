"""Time the offline captioners per image and print a table (run after `source env.sh`).

    python ros2_ws/src/semantic_map/bench/bench_captioning.py [--repeats N]

Renders one storefront and one street object per kind (semantic_map.core.render_images), loads
each captioner once (the OCR engine's load time is printed apart), then times every captioner
on every image ``--repeats`` times: median and p95 per image kind, in milliseconds. The whole
offline set (ocr + colour + shape) is what ``lang2ltl2 map build`` and ``map caption`` run.
"""

from __future__ import annotations

import argparse
import statistics
import time


def _table(rows: list[tuple[str, ...]]) -> str:
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(cell.ljust(width) for cell, width in zip(row, widths, strict=True))
             for row in rows]
    lines.insert(1, "  ".join("-" * width for width in widths))
    return "\n".join(lines)


def main() -> int:
    """Print the captioners' times per image."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="timed runs per image")
    args = parser.parse_args()
    from semantic_map.core.captioning import offline_captioners
    from semantic_map.core.render_images import OBJECT_KINDS, render_object, render_storefront

    images = {"storefront": [render_storefront(name, colour) for name, colour in (
        ("Panera Bread", "green"), ("Joe's Pizza & Pasta", "red"), ("Starbucks", "white"))],
        "object": [render_object(kind, "blue") for kind in OBJECT_KINDS]}
    captioners = offline_captioners()
    started = time.perf_counter()
    captioners[0].caption(images["storefront"][0], "storefront")  # loads the OCR engine
    print(f"OCR engine load and first image: {1000 * (time.perf_counter() - started):.0f} ms")
    rows = [("captioner", "image kind", "images", "median ms", "p95 ms")]
    totals: dict[str, list[float]] = {kind: [0.0] * len(found) for kind, found in images.items()}
    for captioner in captioners:
        for kind, found in images.items():
            times = []
            for index, image in enumerate(found):
                for _ in range(args.repeats):
                    mark = time.perf_counter()
                    captioner.caption(image, kind)
                    elapsed = 1000 * (time.perf_counter() - mark)
                    times.append(elapsed)
                    totals[kind][index] += elapsed / args.repeats
            times.sort()
            rows.append((captioner.source, kind, str(len(found)),
                         f"{statistics.median(times):.0f}",
                         f"{times[min(len(times) - 1, int(0.95 * len(times)))]:.0f}"))
    for kind, per_image in totals.items():
        rows.append(("all three", kind, str(len(per_image)), f"{statistics.median(per_image):.0f}",
                     f"{max(per_image):.0f} (max)"))
    print(_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
