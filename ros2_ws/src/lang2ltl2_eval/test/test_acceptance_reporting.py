"""The evaluation's refusal count (report.refusal_counts) and the calibration's arithmetic."""

from __future__ import annotations

from typing import Any

import pytest
from lang2ltl2_eval.acceptance_calibration import floor_of, quantile
from lang2ltl2_eval.spatial import report
from lang2ltl2_eval.spatial.metrics import CaseOutcome


def _outcome(city: str, full_system: dict[str, Any], right: bool = False) -> CaseOutcome:
    return CaseOutcome(case_id=f"{city}-{id(full_system)}", city=city, seed=0, source="test",
                       sre_count=1, srer=True, lt=True, spg=True, spg_end_to_end=True,
                       full_system=right, details={"full_system": full_system})


def test_refusals_are_counted_by_kind_part_and_cost() -> None:
    outcomes = [
        _outcome("city1", {"ltl": "F a"}, right=True),
        _outcome("city1", {"refusal": "no landmark", "kind": "NoLandmarkMatchError"}),
        _outcome("city1", {"refusal": "weak", "kind": "CommandRefusedError",
                           "weakest_part": "grounding of 'the school'",
                           "right_without_acceptance": True}),
        _outcome("city2", {"refusal": "unsure", "kind": "CommandRefusedError",
                           "weakest_part": "translation", "right_without_acceptance": False}),
        _outcome("city2", {"refusal": "soup", "kind": "CommandRefusedError",
                           "weakest_part": "task", "right_without_acceptance": False}),
    ]
    counts = report.refusal_counts(outcomes)
    overall = counts["overall"]
    assert (overall["n_commands"], overall["refused"], overall["acceptance"]) == (5, 4, 3)
    assert overall["rate"] == pytest.approx(0.8)
    assert overall["acceptance_right_without"] == 1
    assert overall["by_part"] == {"grounding": 1, "translation": 1, "task": 1}
    assert overall["by_kind"] == {"NoLandmarkMatchError": 1, "CommandRefusedError": 3}
    assert counts["cities"]["city1"]["refused"] == 2 and counts["cities"]["city2"]["refused"] == 2
    assert report.refusal_counts([])["overall"]["rate"] is None


def test_the_table_notes_the_refusals() -> None:
    outcomes = [_outcome("city1", {"ltl": "F a"}, right=True),
                _outcome("city1", {"refusal": "weak", "kind": "CommandRefusedError",
                                   "weakest_part": "translation",
                                   "right_without_acceptance": True})]
    summary = {"cities": {}, "overall": {}, "settings": {
        "cities": ["city1"], "seeds": 1, "limit": None, "backend": "embedded", "top_k": 10,
        "ablation": False}, "wall_time_s": 1.0, "refusals": report.refusal_counts(outcomes)}
    table = report.table1_markdown(summary, "lang2ltl2 eval", "today", "abc")
    assert ("Refusals (full system; every command's truth is a task, so each is a false "
            "refusal): 1 of 2 commands (50.00%); by the acceptance checks 1 (translation 1), of "
            "which 1 (50.00%) would have been grounded right without them; by other errors 0."
            ) in table.replace("\n", " ")


def test_quantile_and_floor() -> None:
    values = [0.9, 0.5, 0.7, 0.6, 0.8]
    assert quantile(values, 0.0) == 0.5 and quantile(values, 1.0) == 0.9
    assert quantile(values, 0.5) == pytest.approx(0.7)
    assert quantile(values, 0.125) == pytest.approx(0.55)
    assert floor_of(values, 0.125) == 0.55 and floor_of([0.4499], 0.0) == 0.44
    with pytest.raises(ValueError, match="no values"):
        quantile([], 0.5)
