"""The fuzz soak, bounded (issue 24): a few hundred odd inputs through the core pipeline.

bench/soak_fuzz.py runs 10,000 (and, with --ros, through /ground_command); here every class
gets COUNT_PER_CLASS inputs on the bundled Boston map, with the soak's targets: no crash, no
hang over 10 s, every refusal with a reason, and no accepted input of the random classes.
"""

from __future__ import annotations

import random
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))

import soak_fuzz  # noqa: E402

COUNT_PER_CLASS = 22
HANG_S = 10.0


@pytest.fixture(scope="module")
def boston() -> tuple[object, object]:
    from lang2ltl2_grounding.core.factory import build_pipeline
    from semantic_map.core.paths import bundled_map_path
    from semantic_map.core.storage import load_map

    semantic_map = load_map(bundled_map_path())
    return semantic_map, build_pipeline(semantic_map)


def test_every_class_generates_deterministic_inputs() -> None:
    places = ["Panera Bread", "Citibank"]
    first = list(soak_fuzz.inputs(3 * len(soak_fuzz.CLASSES), 7, places))
    assert first == list(soak_fuzz.inputs(3 * len(soak_fuzz.CLASSES), 7, places))
    assert {kind for kind, _ in first} == set(soak_fuzz.CLASSES)
    rng = random.Random(0)
    assert all(len(soak_fuzz.generate("overlong", rng, places)) > 600 for _ in range(5))
    assert all(soak_fuzz.generate("many_places", rng, places).count(", then") >= 5
               for _ in range(5))
    with pytest.raises(ValueError, match="unknown class"):
        soak_fuzz.generate("nonsense", rng, places)


def test_the_targets_can_be_missed() -> None:
    """misses() names each broken target: a crash, a hang, a silent refusal, a random accept."""
    outcomes = iter([("crash", "KeyError: 'x'"), ("refused", ""), ("accepted", "F a"),
                     ("accepted", "F b"), ("hang", "")])
    items = iter([("soup", "a"), ("symbols", "b"), ("unicode", "c"), ("soup_verb_place", "d"),
                  ("yaml", "e")])
    stats = soak_fuzz.soak(lambda text: next(outcomes), items, HANG_S)
    missed = " | ".join(soak_fuzz.misses(stats))
    assert "soup: 1 crashes" in missed and "symbols: 1 refused without reason" in missed
    assert "unicode: 1 accepted" in missed and "yaml: 1 hangs" in missed
    assert "soup_verb_place" not in missed  # it may read as a task
    assert "| soup (random) | 1 | 0 | 0 | 0 | 1 | 0 |" in soak_fuzz.table(stats, "t")


def test_bounded_soak_through_the_core_pipeline(boston: tuple[object, object]) -> None:
    semantic_map, pipeline = boston
    waypoint = next(iter(semantic_map.waypoints.values()))  # type: ignore[attr-defined]
    answer = soak_fuzz.core_answer(pipeline, (waypoint.x, waypoint.y), HANG_S)
    places = soak_fuzz.map_places(semantic_map)
    count = COUNT_PER_CLASS * len(soak_fuzz.CLASSES)
    stats = soak_fuzz.soak(answer, soak_fuzz.inputs(count, 24, places), HANG_S)
    print("\n" + soak_fuzz.table(stats, f"core pipeline, boston, {count} inputs"))
    assert sum(entry.inputs for entry in stats.values()) == count
    assert not soak_fuzz.misses(stats), soak_fuzz.misses(stats)
    # real commands still get through: a sanity check that the soak is not refusing everything
    assert pipeline.ground("go to Panera Bread, then Citibank",  # type: ignore[attr-defined]
                           (waypoint.x, waypoint.y)).ltl
