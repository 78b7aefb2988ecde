"""LT dataset: loading, fixed splits without utterance leakage, augmentation on train only."""

from __future__ import annotations

import csv

import pytest
from apmdp_planner.core.ltl import are_equivalent, atomic_propositions, prefix_to_infix
from lang2ltl2_grounding.core.lt.dataset import (
    HELD_OUT_FORMULAS,
    SEEDS,
    SYMBOLS,
    augment,
    default_data_dir,
    formula_split,
    load_dataset,
    renamed_utterance,
    symbols_in_order,
    tokenize,
    utterance_split,
)


@pytest.fixture(scope="module")
def examples():  # noqa: ANN201
    return load_dataset()


def test_dataset_loads_all_rows_and_patterns(examples) -> None:  # noqa: ANN001
    assert len(examples) == 1156
    assert len({e.pattern for e in examples}) == 15
    assert len({e.utterance for e in examples}) == 1087


def test_infix_matches_the_pattern_templates(examples) -> None:  # noqa: ANN001
    with (default_data_dir() / "pattern_templates.csv").open(newline="") as handle:
        templates = {(r["pattern_type"], int(r["nprops"])): r["ltl_prefix"]
                     for r in csv.DictReader(handle)}
    for example in examples[::23]:
        template = prefix_to_infix(templates[(example.pattern, example.nprops)])
        assert are_equivalent(example.infix, template), example


@pytest.mark.parametrize("seed", SEEDS)
def test_utterance_split_has_no_leakage(examples, seed: int) -> None:  # noqa: ANN001
    split = utterance_split(examples, seed)
    train = {e.utterance for e in split.train}
    validation = {e.utterance for e in split.validation}
    test = {e.utterance for e in split.test}
    assert not train & test and not train & validation and not validation & test
    assert len(split.train) + len(split.validation) + len(split.test) == len(examples)
    assert 0.09 < len(test) / 1087 < 0.11
    assert utterance_split(examples, seed).test == split.test  # fixed


def test_seeds_give_different_splits(examples) -> None:  # noqa: ANN001
    assert utterance_split(examples, 0).test != utterance_split(examples, 1).test


def test_formula_split_holds_out_whole_formulas(examples) -> None:  # noqa: ANN001
    split = formula_split(examples)
    held = {(e.pattern, e.nprops) for e in split.test}
    assert held == set(HELD_OUT_FORMULAS)
    assert not any((e.pattern, e.nprops) in HELD_OUT_FORMULAS for e in split.train)
    assert not {e.utterance for e in split.train} & {e.utterance for e in split.test}


def test_tokenize_normalizes() -> None:
    assert tokenize("Don't go to A, visit B 3 times!") == [
        "do", "not", "go", "to", "a", "visit", "b", "three", "times"]
    assert symbols_in_order(tokenize("go to c then a, then c")) == ["c", "a"]


def test_augmentation_is_consistent_and_uses_only_train(examples) -> None:  # noqa: ANN001
    split = utterance_split(examples, 0)
    held_out = [e.utterance for e in (*split.validation, *split.test)]
    pairs = augment(split.train, seed=3, compositions=300, templates=400, exclude=held_out)
    test_utterances = {e.utterance for e in split.test}
    train_utterances = {e.utterance for e in split.train}
    compositions = 0
    held_out_renamed = {renamed_utterance(text) for text in held_out}
    for text, prefix in pairs:
        assert text not in test_utterances
        assert renamed_utterance(text) not in held_out_renamed
        formula = prefix_to_infix(list(prefix))
        used = set(atomic_propositions(formula))
        assert used <= set(SYMBOLS)
        assert used <= set(symbols_in_order(tokenize(text))), (text, formula)
        if prefix[0] == "&" and len(prefix) > 5 and any(
                conj in text for conj in ("and also", "; also", "while")):
            compositions += 1
    assert compositions > 20
    plain = augment(split.train, seed=3, compositions=300)
    added = len(pairs) - len(plain)  # the generated commands come on top, a few dropped
    assert 350 <= added <= 400
    generated = [text for text, _ in pairs[:added]]
    assert sum(text in train_utterances for text in generated) < 40
    assert augment(split.train, seed=3, compositions=300, templates=400,
                   exclude=held_out) == pairs  # seeded


def test_formula_holdout_keeps_generated_commands_of_held_out_formulas_out(examples) -> None:  # noqa: ANN001
    from lang2ltl2_grounding.core.lt.dataset import HELD_OUT_FORMULAS, canonical_symbols
    from lang2ltl2_grounding.core.lt.macros import compress
    from lang2ltl2_grounding.core.lt.patterns import pattern_prefix

    split = formula_split(examples)
    pairs = augment(split.train, seed=5, compositions=0, templates=2000,
                    exclude_formulas=HELD_OUT_FORMULAS)
    def renamed(prefix) -> tuple[str, ...]:  # noqa: ANN001  symbols by first appearance
        mapping = canonical_symbols(prefix)
        return compress([mapping.get(token, token) for token in prefix])

    held_out = {renamed(pattern_prefix(pattern, "abc"[:1 if "restricted" in pattern else n],
                                       n if "restricted" in pattern else None))
                for pattern, n in HELD_OUT_FORMULAS}
    assert len(held_out) == len(HELD_OUT_FORMULAS)
    assert not held_out & {renamed(prefix) for _, prefix in pairs}
    # ... whereas without the exclusion the generator makes every one of them
    leaky = augment(split.train, seed=5, compositions=0, templates=2000)
    assert held_out <= {renamed(prefix) for _, prefix in leaky}
