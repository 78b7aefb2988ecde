"""Ambiguity (issue 23): a grounding lists the candidates within the margin as alternatives.

The map has two Starbucks branches (same name and tags, so REG scores them exactly alike) and
one bakery: "the Starbucks" still grounds to one branch and names the other as its
alternative; "the bakery" has none. The same holds through ``lang2ltl2 ground --json`` and
the messages the grounding node sends.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path

import pytest
from lang2ltl2_grounding.conversions import (
    grounded_ltl_msg,
    grounding_from_msg,
    grounding_to_msg,
)
from lang2ltl2_grounding.core.factory import build_pipeline
from lang2ltl2_grounding.core.pipeline import (
    DEFAULT_AMBIGUITY_MARGIN,
    GroundingPipeline,
    with_alternatives,
)
from lang2ltl2_grounding.core.types import (
    Candidate,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
)
from semantic_map.core.model import Edge, Landmark, SemanticMap, Waypoint
from semantic_map.core.storage import save_map


def _grounding(*scores: float, chosen: str = "l0") -> SymbolGrounding:
    candidates = tuple(Candidate(f"l{index}", score) for index, score in enumerate(scores))
    score = next(c.score for c in candidates if c.landmark_id == chosen)
    return SymbolGrounding("a", "the cafe", chosen, score, candidates)


@pytest.mark.parametrize(("scores", "margin", "expected"), [
    ((0.80, 0.79, 0.70), 0.05, ["l1"]),
    ((0.80, 0.80, 0.80, 0.2), 0.0, ["l1", "l2"]),  # margin 0: exact ties only
    ((0.80, 0.79), 0.0, []),
    ((0.80, 0.50), 0.05, []),  # a clear choice
    ((0.80,), 0.05, []),
    ((0.80, 0.76, 0.74), 0.05, ["l1"]),
])
def test_alternatives_are_the_candidates_within_the_margin(scores, margin, expected) -> None:  # noqa: ANN001
    grounding = with_alternatives(_grounding(*scores), margin)
    assert [candidate.landmark_id for candidate in grounding.alternatives] == expected
    assert grounding.landmark_id == "l0"  # the best one is still grounded


def test_the_chosen_landmark_is_never_its_own_alternative() -> None:
    # SPG may choose a candidate that is not first of REG's list; it stays out of the list.
    grounding = with_alternatives(_grounding(0.70, 0.72, chosen="l1"), 0.05)
    assert [c.landmark_id for c in grounding.alternatives] == ["l0"]


@pytest.mark.parametrize("margin", [-0.1, 1.5, float("nan")])
def test_a_margin_outside_zero_to_one_is_refused(margin: float) -> None:
    with pytest.raises(ValueError, match="ambiguity_margin must be in"):
        GroundingPipeline(None, None, None, None, ambiguity_margin=margin)  # type: ignore[arg-type]


def _two_starbucks_map() -> SemanticMap:
    # West branch (0, 0), the bakery (45, 10), Citibank (60, 0), east branch (90, 0): both
    # branches are 46 m from the bakery, only the east one within 50 m of Citibank.
    points = {"w0": (0.0, 0.0), "w1": (45.0, 10.0), "w2": (60.0, 0.0), "w3": (90.0, 0.0)}
    waypoints = {name: Waypoint(name, x, y) for name, (x, y) in points.items()}
    edges = [Edge(a, b, math.dist(points[a], points[b]))
             for a, b in (("w0", "w1"), ("w1", "w2"), ("w2", "w3"))]
    cafe = {"amenity": "cafe", "cuisine": "coffee_shop", "brand": "Starbucks"}
    landmarks = {
        "starbucks_west": Landmark("starbucks_west", "Starbucks", dict(cafe), 0.0, 0.0, "w0"),
        "starbucks_east": Landmark("starbucks_east", "Starbucks", dict(cafe), 90.0, 0.0, "w3"),
        "crumbs_bakery": Landmark("crumbs_bakery", "Crumbs Bakery", {"shop": "bakery"},
                                  45.0, 10.0, "w1"),
        "citibank": Landmark("citibank", "Citibank", {"amenity": "bank"}, 60.0, 0.0, "w2"),
    }
    return SemanticMap("two_starbucks", waypoints, edges, landmarks)


class WrittenOutRecognizer:
    """SRER stand-in: the predicates of each test command written out (SRER is not tested
    here; REG, SPG and the pipeline are)."""

    LIFTED = {
        "go to the Starbucks, then the bakery": LiftedCommand(
            "go to the Starbucks, then the bakery", "go to a, then b",
            (SpatialPredicate("a", "the Starbucks", figure="the Starbucks"),
             SpatialPredicate("b", "the bakery", figure="the bakery"))),
        "go to the Starbucks": LiftedCommand(
            "go to the Starbucks", "go to a",
            (SpatialPredicate("a", "the Starbucks", figure="the Starbucks"),)),
        "go to the Starbucks near the bakery": LiftedCommand(
            "go to the Starbucks near the bakery", "go to a",
            (SpatialPredicate("a", "the Starbucks near the bakery", "near", "Starbucks",
                              ("bakery",)),)),
        "go to the Starbucks near Citibank": LiftedCommand(
            "go to the Starbucks near Citibank", "go to a",
            (SpatialPredicate("a", "the Starbucks near Citibank", "near", "Starbucks",
                              ("Citibank",)),)),
    }

    def recognize(self, command: str) -> LiftedCommand:
        return self.LIFTED[command]


@pytest.fixture(scope="module")
def pipeline() -> Iterator[GroundingPipeline]:
    import lang2ltl2_grounding.core.srer as srer

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(srer, "make_recognizer", lambda *_, **__: WrittenOutRecognizer())
        yield build_pipeline(_two_starbucks_map(), cache_dir="")


def test_two_starbucks_ground_one_and_list_the_other(pipeline: GroundingPipeline) -> None:
    result = pipeline.ground("go to the Starbucks, then the bakery")
    starbucks, bakery = result.groundings
    assert starbucks.landmark_id in {"starbucks_west", "starbucks_east"}
    other = ({"starbucks_west", "starbucks_east"} - {starbucks.landmark_id}).pop()
    assert [c.landmark_id for c in starbucks.alternatives] == [other]
    assert starbucks.alternatives[0].score == pytest.approx(starbucks.score, abs=1e-6)
    assert bakery.landmark_id == "crumbs_bakery" and bakery.alternatives == ()
    assert starbucks.landmark_id in result.ltl  # grounded all the same


def test_a_spatial_expression_lists_the_other_fitting_figure(
    pipeline: GroundingPipeline,
) -> None:
    (near_bakery,) = pipeline.ground("go to the Starbucks near the bakery").groundings
    other = ({"starbucks_west", "starbucks_east"} - {near_bakery.landmark_id}).pop()
    assert [c.landmark_id for c in near_bakery.alternatives] == [other]
    # Near Citibank only the east branch fits: the relation settles it.
    (near_bank,) = pipeline.ground("go to the Starbucks near Citibank").groundings
    assert near_bank.landmark_id == "starbucks_east" and near_bank.alternatives == ()


def test_the_margin_is_a_parameter(pipeline: GroundingPipeline) -> None:
    assert pipeline.ambiguity_margin == DEFAULT_AMBIGUITY_MARGIN
    wide = replace(pipeline, ambiguity_margin=1.0)
    (grounding,) = wide.ground("go to the Starbucks").groundings
    assert {c.landmark_id for c in grounding.alternatives} == (
        {c.landmark_id for c in grounding.candidates} - {grounding.landmark_id})


def test_alternatives_travel_in_the_messages() -> None:
    grounding = with_alternatives(_grounding(0.81, 0.80, 0.3), 0.05)
    message = grounding_to_msg(grounding)
    assert [(c.landmark_id, c.score) for c in message.alternatives] == [("l1", 0.80)]
    assert grounding_from_msg(message) == grounding


def test_the_grounded_ltl_message_carries_them(pipeline: GroundingPipeline) -> None:
    result = pipeline.ground("go to the Starbucks")
    message = grounded_ltl_msg(result, command=result.command)
    (symbol,) = message.groundings
    assert len(symbol.alternatives) == 1 and symbol.alternatives[0].landmark_id != (
        symbol.landmark_id)


def test_lang2ltl2_ground_json_shows_them(tmp_path: Path, capsys, monkeypatch) -> None:  # noqa: ANN001
    import lang2ltl2_grounding.core.srer as srer
    from lang2ltl2_grounding.cli import build_parser, run

    monkeypatch.setattr(srer, "make_recognizer", lambda *_, **__: WrittenOutRecognizer())
    save_map(_two_starbucks_map(), tmp_path / "map")
    code = run(build_parser(), ["ground", "go to the Starbucks", "--map", str(tmp_path / "map"),
                                "--json"])
    answer = json.loads(capsys.readouterr().out)
    assert code == 0 and answer["success"]
    (grounding,) = answer["groundings"]
    assert len(grounding["alternatives"]) == 1
    assert grounding["alternatives"][0]["landmark_id"].startswith("starbucks_")
    assert grounding["alternatives"][0]["landmark_id"] != grounding["landmark_id"]
    code = run(build_parser(), ["ground", "go to the Starbucks", "--map", str(tmp_path / "map"),
                                "--ambiguity-margin", "-1"])
    assert code == 2 and "ambiguity_margin must be in" in capsys.readouterr().err
