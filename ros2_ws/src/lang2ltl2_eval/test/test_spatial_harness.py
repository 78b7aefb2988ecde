"""The Table 1 harness: scoring rules, averages, failure files, results.md, JSON, the CLI.

Fast: hand-made outcomes and fake steps (no model is loaded).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import pytest
from lang2ltl2_eval import cli
from lang2ltl2_eval.spatial import report
from lang2ltl2_eval.spatial.cases import EvalCase, ExpressionTruth
from lang2ltl2_eval.spatial.harness import EvalSettings, run_evaluation
from lang2ltl2_eval.spatial.metrics import (
    METRICS,
    CaseOutcome,
    PhraseOutcome,
    canonical_relation,
    mean_std,
    normalize_phrase,
    seed_accuracy,
    srer_matches,
    summarize_run,
)
from lang2ltl2_eval.spatial.steps import MemoTranslator, StepFactory
from lang2ltl2_grounding.core.errors import NoLandmarkMatchError, TranslationError
from lang2ltl2_grounding.core.pipeline import GroundingPipeline
from lang2ltl2_grounding.core.types import (
    Candidate,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)
from semantic_map.core.model import Landmark, SemanticMap, Waypoint

# ------------------------------------------------------------------------------ scoring rules


@pytest.mark.parametrize(("phrase", "normal"), [
    ("The red car,", "red car"),
    ("  the   Red  Car  ", "red car"),
    ("a bakery.", "bakery"),
    ("An old bank", "old bank"),
    ("Creativo ! Academy", "creativo!academy"),
    ("Creativo! Academy", "creativo!academy"),
    ("the", "the"),
    ("Théâtre", "théâtre"),
])
def test_phrases_are_normalized_for_exact_match(phrase: str, normal: str) -> None:
    assert normalize_phrase(phrase) == normal


def test_relations_are_compared_canonically() -> None:
    assert canonical_relation("across from") == "opposite to"
    assert canonical_relation("To the left of") == canonical_relation("left of")
    assert canonical_relation("") == ""
    assert canonical_relation("floating above") == "floating above"


def test_the_near_family_is_one_relation_and_the_others_stay_apart() -> None:
    from lang2ltl2_eval.spatial.metrics import same_relation

    assert same_relation("by", "near") and same_relation("right by", "close to")
    assert same_relation("beside", "next to") and same_relation("across from", "opposite to")
    assert not same_relation("by", "at") and not same_relation("near", "north of")
    assert not same_relation("left of", "right of") and not same_relation("by", "")


def _truth(symbol: str, text: str, relation: str = "", figure: str = "",
           grounds: tuple[str, ...] = ()) -> ExpressionTruth:
    return ExpressionTruth(symbol=symbol, text=text, relation=relation, figure=figure or text,
                           grounds=grounds, figure_landmark=f"lm_{symbol}",
                           ground_landmarks=tuple(f"g_{symbol}{i}" for i in range(len(grounds))))


def _predicate(symbol: str, expression: str, relation: str = "", figure: str = "",
               grounds: tuple[str, ...] = ()) -> SpatialPredicate:
    return SpatialPredicate(symbol=symbol, expression=expression, relation=relation,
                            figure=figure or expression, grounds=grounds)


TRUTH = (_truth("a", "the red car across from the bank", "opposite to", "the red car",
                ("the bank",)),
         _truth("c", "Starbucks"), _truth("b", "the cafe"))
TRUTH_LIFTED = "go to a, then c and b"


def test_srer_exact_match_renames_symbols_by_position() -> None:
    predicted = (_predicate("a", "the red car across from the bank", "across from", "Red car",
                            ("bank",)),
                 _predicate("b", "Starbucks"), _predicate("c", "The cafe"))
    assert srer_matches(predicted, "Go to a then b and c.", TRUTH, TRUTH_LIFTED)


@pytest.mark.parametrize(("predicted", "lifted"), [
    # a wrong relation
    ((_predicate("a", "x", "left of", "red car", ("bank",)), _predicate("b", "Starbucks"),
      _predicate("c", "cafe")), "go to a then b and c"),
    # a wrong ground
    ((_predicate("a", "x", "opposite to", "red car", ("bakery",)), _predicate("b", "Starbucks"),
      _predicate("c", "cafe")), "go to a then b and c"),
    # a missing expression
    ((_predicate("a", "x", "opposite to", "red car", ("bank",)), _predicate("b", "Starbucks")),
     "go to a then b and the cafe"),
    # symbols in other places of the lifted command
    ((_predicate("a", "x", "opposite to", "red car", ("bank",)), _predicate("b", "Starbucks"),
      _predicate("c", "cafe")), "go to a then c and b"),
    # an extra word
    ((_predicate("a", "x", "opposite to", "red car", ("bank",)), _predicate("b", "Starbucks"),
      _predicate("c", "cafe")), "go to a then b and c now"),
])
def test_srer_exact_match_rejects(predicted: tuple[SpatialPredicate, ...], lifted: str) -> None:
    assert not srer_matches(predicted, lifted, TRUTH, TRUTH_LIFTED)


def _outcome(city: str, seed: int, right: bool = True, ranks: tuple[int | None, ...] = (1,),
             **stages: bool) -> CaseOutcome:
    values = {name: right for name in ("srer", "lt", "spg", "spg_end_to_end", "full_system")}
    values.update(stages)
    phrases = [PhraseOutcome("a", "figure", "the cafe", "cafe", rank) for rank in ranks]
    return CaseOutcome(case_id=f"{city}-{seed}", city=city, seed=seed, source="generated",
                       sre_count=len(ranks), phrases=phrases, **values)


def test_the_lifted_article_an_counts_as_a() -> None:
    from lang2ltl2_eval.spatial.metrics import normalize_lifted

    assert normalize_lifted("grab an cup at a.", "ab") == normalize_lifted("Grab a cup at a", "ab")
    assert normalize_lifted("go to the a", "ab") == "go to a"
    assert normalize_lifted("go to b", "ab") != normalize_lifted("go to a", "ab")


def test_reg_top_k_counts_phrases() -> None:
    outcomes = [_outcome("city1", 0, ranks=(1, 3)), _outcome("city1", 0, ranks=(7, None))]
    assert seed_accuracy(outcomes, "reg_top1") == 0.25
    assert seed_accuracy(outcomes, "reg_top5") == 0.5
    assert seed_accuracy(outcomes, "reg_top10") == 0.75
    assert seed_accuracy([], "reg_top10") is None
    with pytest.raises(ValueError, match="unknown metric"):
        seed_accuracy(outcomes, "speed")


def test_mean_and_std_over_seeds_and_the_overall_pooling() -> None:
    outcomes = [
        # city1: seed 0 2/2 right, seed 1 0/2 right -> mean 0.5, std 0.5
        _outcome("city1", 0), _outcome("city1", 0),
        _outcome("city1", 1, False), _outcome("city1", 1, False),
        # city2: seed 0 1/1, seed 1 1/3
        _outcome("city2", 0),
        _outcome("city2", 1), _outcome("city2", 1, False), _outcome("city2", 1, False),
    ]
    summary = summarize_run(outcomes)
    city1 = summary["cities"]["city1"]["full_system"]
    assert city1 == {"mean": 0.5, "std": 0.5}
    city2 = summary["cities"]["city2"]["full_system"]
    assert city2["mean"] == pytest.approx((1 + 1 / 3) / 2)
    assert city2["std"] == pytest.approx((1 - 1 / 3) / 2)
    # overall pools a seed's cases first: seed 0 3/3, seed 1 1/5
    overall = summary["overall"]["full_system"]
    assert overall["mean"] == pytest.approx((1 + 0.2) / 2)
    assert overall["std"] == pytest.approx((1 - 0.2) / 2)
    assert summary["overall"]["n_commands"] == 8
    assert summary["cities"]["city2"]["n_commands"] == 4
    assert mean_std([None, 0.5]) == {"mean": 0.5, "std": 0.0}
    assert mean_std([]) == {"mean": None, "std": None}


def test_the_full_system_is_split_by_image_only_objects() -> None:
    from lang2ltl2_eval.spatial.report import image_object_split

    outcomes = [_outcome("city1", 0), _outcome("city1", 0, False),
                _outcome("city2", 0, False), _outcome("city1", 1)]
    outcomes[1].image_objects = outcomes[2].image_objects = True
    split = image_object_split(outcomes)
    assert split["without"]["n_commands"] == 2 and split["with"]["n_commands"] == 2
    assert split["without"]["full_system"] == {"mean": 1.0, "std": 0.0}
    assert split["with"]["full_system"] == {"mean": 0.0, "std": 0.0}  # seed 0 only
    empty = image_object_split([_outcome("city1", 0)])
    assert empty["with"] == {"n_commands": 0, "full_system": None}


def test_the_first_failure_follows_the_pipeline_order() -> None:
    assert _outcome("c", 0).first_failure is None
    assert _outcome("c", 0, srer=False, lt=False).first_failure == "srer"
    assert _outcome("c", 0, lt=False, spg=False).first_failure == "lt"
    assert _outcome("c", 0, ranks=(1, None), spg=False).first_failure == "reg"
    assert _outcome("c", 0, spg=False).first_failure == "spg"
    assert _outcome("c", 0, full_system=False).first_failure == "full_system"
    # SPG from SRER's predicates wrong while the whole formula is still right: last
    assert _outcome("c", 0, spg_end_to_end=False).first_failure == "spg_end_to_end"
    assert _outcome("c", 0, spg_end_to_end=False, full_system=False).first_failure == (
        "full_system")


# --------------------------------------------------------------------------------- fake steps

LANDMARKS = {
    "cafe": Landmark("cafe", "Blue Cafe", {"amenity": "cafe"}, 0.0, 10.0, "w0"),
    "bank": Landmark("bank", "Bank", {"amenity": "bank"}, 0.0, 20.0, "w0"),
    "red_car": Landmark("red_car", "", {"object": "car", "colour": "red"}, 5.0, 20.0, "w0"),
}
FAKE_MAP = SemanticMap("city1", {"w0": Waypoint("w0", 0.0, 0.0)}, [], dict(LANDMARKS))


def _case(index: int, seed: int, city: str = "city1") -> EvalCase:
    if index == 0:  # everything right
        expressions = (ExpressionTruth("a", "the cafe", figure="the cafe",
                                       figure_landmark="cafe"),
                       ExpressionTruth("b", "the red car near the bank", "near", "the red car",
                                       ("the bank",), "red_car", ("bank",)))
        return EvalCase(f"{city}-{seed}-0", city, seed, "generated", "sequenced_visit",
                        "go to the cafe then the red car near the bank", "go to a then b",
                        "F(a & F b)", expressions, "F(cafe & F red_car)")
    # index 1: REG finds nothing for "the moon": REG, SPG and the full system are wrong
    expressions = (ExpressionTruth("a", "the moon", figure="the moon", figure_landmark="bank"),)
    return EvalCase(f"{city}-{seed}-1", city, seed, "generated", "visit", "visit the moon",
                    "visit a", "F a", expressions, "F bank")


class FakeRecognizer:
    def __init__(self) -> None:
        self.calls: list[str] = []

    def recognize(self, command: str) -> LiftedCommand:
        self.calls.append(command)
        if command.startswith("go to"):
            return LiftedCommand(command, "go to a then b", (
                SpatialPredicate("a", "the cafe", "", "the cafe"),
                SpatialPredicate("b", "the red car near the bank", "near", "the red car",
                                 ("the bank",))))
        return LiftedCommand(command, "visit a", (SpatialPredicate("a", "the moon", "",
                                                                   "the moon"),))


class FakeTranslator:
    def __init__(self) -> None:
        self.batches: list[list[str]] = []

    def translate(self, lifted_command: str) -> Translation:
        raise AssertionError("the harness translates in batches")

    def translate_batch(self, commands: list[str]) -> list[Translation | TranslationError]:
        self.batches.append(list(commands))
        table = {"go to a then b": "F(a & F b)", "visit a": "F a"}
        return [Translation(table[c]) if c in table else TranslationError(c) for c in commands]


class FakeRanker:
    embedder = None

    def rank_many(self, phrases: list[str], top_k: int = 10) -> list[list[Candidate]]:
        table = {"the cafe": ["cafe", "bank"], "the red car": ["red_car", "cafe"],
                 "the bank": ["bank", "cafe"]}
        answers = []
        for phrase in phrases:
            if phrase not in table:
                raise NoLandmarkMatchError(f"no landmark matches {phrase!r}")
            answers.append([Candidate(i, 0.9 - 0.1 * n) for n, i in enumerate(table[phrase])])
        return answers


def fake_grounder(predicate: SpatialPredicate, figure: list[Candidate],
                  grounds: list[list[Candidate]], robot_xy: tuple[float, float]
                  ) -> SymbolGrounding:
    return SymbolGrounding(predicate.symbol, predicate.expression, figure[0].landmark_id,
                           figure[0].score)


def _fake_factory() -> tuple[StepFactory, FakeRecognizer, FakeTranslator]:
    recognizer, translator = FakeRecognizer(), FakeTranslator()

    def build(semantic_map: SemanticMap, backends: object, top_k: int = 10,
              max_distance_m: float = 50.0) -> GroundingPipeline:
        return GroundingPipeline(recognizer, translator, FakeRanker(), fake_grounder,
                                 map_name=semantic_map.name, top_k=top_k)

    return StepFactory(build=build), recognizer, translator


def _fake_run(tmp_path: Path, handwritten: bool = False) -> object:
    factory, _, _ = _fake_factory()
    return run_evaluation(
        EvalSettings(cities=("city1", "city2"), seeds=2, ablation=False,
                     handwritten=handwritten),
        progress=False, factory=factory,
        load_map=lambda city, cache: FAKE_MAP,
        generate=lambda semantic_map, city, seed, limit: [_case(0, seed, city),
                                                          _case(1, seed, city)],
        handwritten_dir=tmp_path / "handwritten")


def test_the_harness_scores_every_stage_with_fake_steps(tmp_path: Path) -> None:
    factory, recognizer, translator = _fake_factory()
    run = run_evaluation(
        EvalSettings(cities=("city1",), seeds=1, ablation=False), progress=False,
        factory=factory, load_map=lambda city, cache: FAKE_MAP,
        generate=lambda semantic_map, city, seed, limit: [_case(0, seed), _case(1, seed)])
    right, wrong = run.outcomes
    assert (right.srer, right.lt, right.reg, right.spg, right.spg_end_to_end,
            right.full_system) == (True,) * 6
    assert [p.rank for p in right.phrases] == [1, 1, 1]
    assert right.details["full_system"]["ltl"].replace(" ", "") == "F(cafe&Fred_car)"
    assert (wrong.srer, wrong.lt, wrong.reg, wrong.spg, wrong.full_system) == (
        True, True, False, False, False)
    assert wrong.first_failure == "reg"
    assert "no landmark matches" in wrong.phrases[0].error
    assert "refusal" in wrong.details["full_system"]
    # each command recognized once, one LT batch per city and seed (the full system reuses it)
    assert sorted(recognizer.calls) == sorted(case.command for case in run.cases)
    assert translator.batches == [["go to a then b", "visit a"]]


def test_memo_translator_keeps_refusals() -> None:
    memo = MemoTranslator(FakeTranslator())
    memo.prefetch(["visit a", "fly to a"])
    assert memo.translate("visit a").lifted_ltl == "F a"
    with pytest.raises(TranslationError):
        memo.translate("fly to a")


# ------------------------------------------------------------------------- report and files


def test_the_drawn_captions_upper_bound_adds_a_caption_to_image_only_objects_alone() -> None:
    from lang2ltl2_eval.spatial.steps import DRAWN_CAPTION_SOURCE, _strip_landmarks
    from semantic_map.core.render_images import DrawnFacts

    bike = Landmark("red_bicycle", "", {}, 1.0, 2.0, "w1")
    shop = Landmark("panera", "Panera Bread", {"amenity": "cafe"}, 3.0, 4.0, "w2")
    drawn = {"red_bicycle": DrawnFacts("object", "red", "bicycle"),
             "panera": DrawnFacts("storefront", "yellow", sign_text="Panera Bread")}
    kept = {lm.id: lm for lm in _strip_landmarks([bike, shop], "drawn_captions", drawn)}
    (caption,) = kept["red_bicycle"].captions
    assert (caption.text, caption.source) == ("A red bicycle on the sidewalk.",
                                             DRAWN_CAPTION_SOURCE)
    assert kept["panera"] == shop
    assert _strip_landmarks([bike], "drawn_captions", {}) == [bike]  # a map nobody drew


def test_a_failure_file_line_round_trips(tmp_path: Path) -> None:
    run = _fake_run(tmp_path)
    paths = report.write_failure_files(tmp_path / "out", run.cases, run.outcomes)
    assert [p.name for p in paths] == ["failures_city1.jsonl", "failures_city2.jsonl"]
    records = report.read_failures(paths[0])
    assert len(records) == 2  # the "moon" case of each seed
    failed = [c for c, o in zip(run.cases, run.outcomes, strict=True)
              if o.failed and c.city == "city1"]
    assert [r["case"] for r in records] == failed
    assert {r["first_failure"] for r in records} == {"reg"}
    stages = records[0]["stages"]
    assert set(stages) >= {"srer", "lt", "reg", "spg", "full_system"}
    assert stages["reg"][0]["phrase"] == "the moon"


def test_results_section_is_replaced_between_the_markers_only(tmp_path: Path) -> None:
    before = ("# Results\n\nintro\n\n" + report.TABLE1_START + "\nold table\n"
              + report.TABLE1_END + "\n\n## Other figure\n\n<!-- other:start -->\nkeep\n")
    path = tmp_path / "results.md"
    path.write_text(before, encoding="utf-8")
    report.write_results(path, "| new | table |\n")
    after = path.read_text(encoding="utf-8")
    assert after == before.replace("old table", "| new | table |")
    # missing markers are appended, the rest kept
    path.write_text("# Results\n\nsomething else", encoding="utf-8")
    report.write_results(path, "T")
    assert path.read_text(encoding="utf-8") == (
        f"# Results\n\nsomething else\n\n{report.TABLE1_START}\nT\n{report.TABLE1_END}\n")
    # a missing file is created with a title
    fresh = tmp_path / "docs" / "results.md"
    report.write_results(fresh, "T")
    text = fresh.read_text(encoding="utf-8")
    assert text.startswith("# Results") and f"{report.TABLE1_START}\nT\n" in text
    with pytest.raises(ValueError, match="comes before"):
        report.replace_section(f"{report.TABLE1_END}\n{report.TABLE1_START}\n", "T")


def test_the_json_has_every_required_key(tmp_path: Path) -> None:
    run = _fake_run(tmp_path, handwritten=True)
    summary = json.loads(json.dumps(report.summary_json(run)))
    for scope in (*summary["cities"].values(), summary["overall"]):
        for metric in (*METRICS, "spg_end_to_end"):
            assert set(scope[metric]) == {"mean", "std"}
        assert scope["n_commands"] > 0
    assert list(summary["cities"]) == ["city1", "city2"]
    assert summary["overall"]["n_commands"] == 8
    assert summary["overall"]["full_system"] == {"mean": 0.5, "std": 0.0}
    assert summary["settings"]["cities"] == ["city1", "city2"]
    assert summary["settings"]["seed_values"] == [0, 1]
    assert summary["wall_time_s"] >= 0
    assert "no hand-written cases" in summary["handwritten"]["note"]
    table = report.table1_markdown(summary, "lang2ltl2 eval", "today", "abc1234")
    assert "| city1 |" in table and "93.53 ± 4.33" in table
    assert "n/a (not in our source)" in table and "`abc1234`" in table
    assert "50.00 ± 0.00" in table
    assert "Hand-written cases: no hand-written cases" in table


# ------------------------------------------------------------------------------------ the CLI


def _parse(argv: list[str]) -> argparse.Namespace:
    return cli.build_parser().parse_args(argv)


def test_eval_options_parse() -> None:
    args = _parse(["eval"])
    assert args.cities == ("city1", "city2", "city3", "city4", "auckland", "blackstone",
                           "helsinki")
    assert (args.seeds, args.limit, args.json, args.backend, args.ablation) == (
        5, None, None, "embedded", None)
    assert args.out == Path("eval_results")
    args = _parse(["eval", "--cities", "city1, helsinki", "--seeds", "2", "--limit", "3",
                   "--json", "x.json", "--out", "o", "--handwritten", "--no-ablation",
                   "--no-write-results", "--backend", "remote", "--base-url", "http://h/v1",
                   "--model", "m", "--api-key-env", "KEY"])
    assert args.cities == ("city1", "helsinki")
    assert (args.seeds, args.limit, args.json, args.out) == (2, 3, Path("x.json"), Path("o"))
    assert args.handwritten and args.no_write_results and args.ablation is False
    assert (args.backend, args.base_url, args.model, args.api_key_env) == (
        "remote", "http://h/v1", "m", "KEY")


@pytest.mark.parametrize("argv", [
    ["eval", "--cities", "city1,paris"],
    ["eval", "--seeds", "0"],
    ["eval", "--results", "r.md", "--no-write-results"],
])
def test_bad_eval_options_are_usage_errors(argv: list[str],
                                           capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        _parse(argv)
    assert exit_info.value.code == 2
    if "paris" in argv[-1]:
        err = capsys.readouterr().err
        assert "unknown city 'paris'" in err and "city1,city2,city3,city4,auckland" in err


def test_remote_without_a_server_is_refused(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["eval", "--backend", "remote", "--no-write-results"]) == 2
    assert "--base-url and --model" in capsys.readouterr().err


@pytest.mark.parametrize("line", [
    "not json",
    '{"id": "x-city1-001", "city": "city1", "command": "go to nowhere", "formula": "F nowhere",'
    ' "expressions": [{"text": "nowhere", "landmark": "nowhere"}]}',
])
def test_a_broken_hand_written_file_is_an_evaluation_error_naming_it(tmp_path, line):
    from lang2ltl2_eval.spatial.errors import EvaluationError
    from lang2ltl2_eval.spatial.harness import handwritten_cases
    from semantic_map.core.cities import build_city

    semantic_map = build_city("city1", tmp_path / "city1")
    path = tmp_path / "handwritten" / "author-city1.jsonl"
    path.parent.mkdir()
    path.write_text(line + "\n", encoding="utf-8")
    with pytest.raises(EvaluationError, match="author-city1.jsonl"):
        handwritten_cases(lambda city: semantic_map, path.parent)
