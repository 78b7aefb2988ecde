"""The Table 1 harness: a whole run of ``lang2ltl2 eval`` over maps, seeds and cases.

:func:`run_evaluation` loads each city's map (:mod:`.maps`), builds its steps once
(:mod:`.steps`), generates the cases of every seed (:mod:`.generate`) and scores them stage by
stage (:mod:`.scoring`), then the hand-written cases when asked. The outcomes, with the settings
and times, come back as an :class:`EvalRun` for :mod:`.report` and :mod:`.figures`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from semantic_map.core.model import SemanticMap

from lang2ltl2_eval.spatial.cases import EvalCase
from lang2ltl2_eval.spatial.errors import EvaluationError
from lang2ltl2_eval.spatial.maps import CITIES, DEFAULT_MAP_CACHE, load_or_build_map
from lang2ltl2_eval.spatial.metrics import CaseOutcome
from lang2ltl2_eval.spatial.scoring import CaseScorer
from lang2ltl2_eval.spatial.steps import ABLATION_VARIANTS, MapSteps, StepFactory

__all__ = [
    "HANDWRITTEN_DIR",
    "EvalRun",
    "EvalSettings",
    "backend_choice",
    "generated_cases",
    "handwritten_cases",
    "run_evaluation",
]

#: Where hand-written cases live (``--handwritten``), one JSONL file per author or topic.
HANDWRITTEN_DIR = Path(__file__).resolve().parent / "data" / "handwritten"


@dataclass(frozen=True)
class EvalSettings:
    """What ``lang2ltl2 eval`` was asked to do (recorded in the JSON and under the table)."""

    cities: tuple[str, ...] = CITIES
    seeds: int = 5
    #: The first seed: seeds first_seed .. first_seed + seeds - 1. Table 1 uses 0-4; a
    #: development run looks at other seeds (e.g. 100) so the table's cases stay unread.
    first_seed: int = 0
    limit: int | None = None
    backend: str = "embedded"
    base_url: str = ""
    model: str = ""
    embedding_model: str = ""
    api_key_env: str = "OPENAI_API_KEY"
    timeout_s: float = 30.0
    handwritten: bool = False
    ablation: bool = True
    map_cache: str = DEFAULT_MAP_CACHE
    top_k: int = 10
    #: SPG also searches the landmarks near the grounds (``build_pipeline(spatial_search=)``).
    spatial_search: bool = True
    #: The SRER tagger keeps the map's landmark names whole (``core/srer/gazetteer.py``).
    gazetteer: bool = True

    def as_dict(self) -> dict[str, Any]:
        """Return the settings as JSON-ready data (the key's variable name, never its value)."""
        from dataclasses import asdict

        data = asdict(self)
        data["cities"] = list(self.cities)
        data["seed_values"] = list(self.seed_values())
        return data

    def seed_values(self) -> range:
        """Return the generator seeds of the run."""
        return range(self.first_seed, self.first_seed + self.seeds)


@dataclass
class EvalRun:
    """The outcomes of a run, with its settings, times and remarks."""

    settings: EvalSettings
    outcomes: list[CaseOutcome]
    #: The generated cases, parallel to ``outcomes``.
    cases: list[EvalCase]
    handwritten: list[CaseOutcome] = field(default_factory=list)
    #: The hand-written cases, parallel to ``handwritten``.
    handwritten_cases: list[EvalCase] = field(default_factory=list)
    handwritten_note: str = ""
    wall_time_s: float = 0.0
    timings_s: dict[str, float] = field(default_factory=dict)


def backend_choice(settings: EvalSettings) -> Any:
    """Return the BackendChoice of the settings: every learned step embedded, or remote."""
    from lang2ltl2_grounding.core.factory import BackendChoice

    if settings.backend == "embedded":
        return BackendChoice()
    if settings.backend != "remote":
        raise EvaluationError(f"unknown backend {settings.backend!r}; use embedded or remote")
    if not settings.base_url or not settings.model:
        raise EvaluationError("--backend remote needs --base-url and --model (e.g. --base-url "
                              "http://127.0.0.1:8000/v1 --model NAME)")
    common = {"base_url": settings.base_url, "api_key_env": settings.api_key_env,
              "timeout_s": settings.timeout_s}
    return BackendChoice(
        srer="remote", lt="remote", embeddings="remote",
        options={"srer": {**common, "model": settings.model},
                 "lt": {**common, "model": settings.model},
                 "embeddings": {**common, "model": settings.embedding_model or settings.model}})


def generated_cases(semantic_map: SemanticMap, city: str, seed: int,
                    limit: int | None) -> list[EvalCase]:
    """Return the generator's cases (``spatial/generate.py``) for one city and seed."""
    try:
        from lang2ltl2_eval.spatial import generate
    except ImportError as error:
        raise EvaluationError(
            "the case generator lang2ltl2_eval.spatial.generate.generate_cases is not there "
            f"yet ({error}); score hand-written cases with --handwritten meanwhile") from error
    options: dict[str, Any] = {}
    index_type = getattr(generate, "MapIndex", None)
    if index_type is not None:  # one index of the map for all its seeds
        cached = _MAP_INDEXES.get(id(semantic_map))
        if cached is None or cached[0] is not semantic_map:
            cached = (semantic_map, index_type(semantic_map))
            _MAP_INDEXES[id(semantic_map)] = cached
        options["index"] = cached[1]
    return list(generate.generate_cases(semantic_map, city, seed, limit=limit, **options))


_MAP_INDEXES: dict[int, tuple[SemanticMap, Any]] = {}


def handwritten_cases(map_for: Callable[[str], SemanticMap],
                      folder: Path = HANDWRITTEN_DIR) -> tuple[list[EvalCase], str]:
    """Return the hand-written cases of ``folder/*.jsonl`` and a sentence saying what was read.

    Each file is an author's records for one city (the spec's format, ``handwritten.py``),
    checked against that city's map (``map_for(city)``) and turned into cases; a file with a
    problem raises EvaluationError naming it, so a broken file is never scored silently.
    """
    import json

    from lang2ltl2_eval.spatial.handwritten import load_handwritten

    files = sorted(folder.glob("*.jsonl")) if folder.is_dir() else []
    cases: list[EvalCase] = []
    for path in files:
        first = next((line for line in path.read_text(encoding="utf-8").splitlines()
                      if line.strip()), "")
        if not first:
            continue
        try:
            city = str(json.loads(first).get("city", ""))
            cases += load_handwritten(path, map_for(city), city)
        except ValueError as error:  # a problem of the file (CaseError, JSON, the checker)
            raise EvaluationError(f"hand-written file {path}: {error}") from error
    if not cases:
        return [], f"no hand-written cases in {folder} (the folder is empty or missing)"
    return cases, f"{len(cases)} hand-written cases from {len(files)} file(s) in {folder}"


def run_evaluation(
    settings: EvalSettings,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
    generate: Callable[[SemanticMap, str, int, int | None], list[EvalCase]] = generated_cases,
    load_map: Callable[[str, str], SemanticMap] | None = None,
    factory: StepFactory | None = None,
    handwritten_dir: Path = HANDWRITTEN_DIR,
) -> EvalRun:
    """Score every city and seed of the settings (and the hand-written cases if asked).

    ``generate``, ``load_map`` and ``factory`` are the generator, map loader and step factory
    (the tests pass fakes). Raises EvaluationError when a map or the generator is unusable.
    """
    from tqdm import tqdm

    say = log or (lambda message: None)
    started = time.perf_counter()
    timings: dict[str, float] = {}
    loader = load_map or (lambda city, cache: load_or_build_map(city, cache, log=say))
    factory = factory or StepFactory(backend_choice(settings), top_k=settings.top_k,
                                     spatial_search=settings.spatial_search,
                                     gazetteer=settings.gazetteer)
    variants = tuple(ABLATION_VARIANTS) if settings.ablation else ()
    outcomes: list[CaseOutcome] = []
    scored: list[EvalCase] = []
    written: list[EvalCase] = []
    steps_by_city: dict[str, MapSteps] = {}

    def steps_for(city: str) -> MapSteps:
        if city not in steps_by_city:
            mark = time.perf_counter()
            semantic_map = loader(city, settings.map_cache)
            timings["maps_s"] = timings.get("maps_s", 0.0) + time.perf_counter() - mark
            mark = time.perf_counter()
            steps_by_city[city] = factory.steps(city, semantic_map)
            timings["steps_s"] = timings.get("steps_s", 0.0) + time.perf_counter() - mark
        return steps_by_city[city]

    with tqdm(total=0, desc="eval", unit="case", disable=not progress, dynamic_ncols=True) as bar:
        for city in settings.cities:
            steps = steps_for(city)
            scorer = CaseScorer(steps, settings.top_k, variants, timings)
            for seed in settings.seed_values():
                bar.set_postfix_str(f"{city} seed {seed}: generating")
                mark = time.perf_counter()
                cases = generate(steps.semantic_map, city, seed, settings.limit)
                timings["generate_s"] = timings.get("generate_s", 0.0) + (
                    time.perf_counter() - mark)
                bar.total += len(cases)
                bar.set_postfix_str(f"{city} seed {seed}")
                outcomes += scorer.score_batch(cases, bar.update)
                scored += cases
        handwritten: list[CaseOutcome] = []
        note = ""
        if settings.handwritten:
            found, note = handwritten_cases(
                lambda city: steps_for(city).semantic_map, handwritten_dir)
            say(note)
            bar.total += len(found)
            for city in dict.fromkeys(case.city for case in found):
                scorer = CaseScorer(steps_for(city), settings.top_k, variants, timings)
                group = [case for case in found if case.city == city]
                handwritten += scorer.score_batch(group, bar.update)
                written += group
    return EvalRun(settings, outcomes, scored, handwritten, written, note,
                   time.perf_counter() - started, timings)
