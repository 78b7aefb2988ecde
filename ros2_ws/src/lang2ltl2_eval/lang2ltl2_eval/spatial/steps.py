"""The pipeline's steps over each evaluation map, for the Table 1 harness.

:class:`StepFactory` builds one :class:`MapSteps` per map with
``lang2ltl2_grounding.core.factory.build_pipeline`` (no ROS). The models load once per run: the
first map's pipeline keeps its recognizer and translator, and every later map's pipeline (built
by the same factory, for its ranker and grounder) borrows them. Both are wrapped in memos
(:class:`MemoRecognizer`, :class:`MemoTranslator`), so the full system reuses the SRER and LT
answers the stages already computed, and the translator sees one batch per city and seed.

The landmark-text ablation (:data:`ABLATION_VARIANTS`) ranks with other rankers over the same
map (:meth:`MapSteps.variant_ranker`): the ranker's text modes, and the paper's modality split
done on the landmarks' data (captions removed; names and tags removed).
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

from lang2ltl2_grounding.core.errors import GroundingError
from lang2ltl2_grounding.core.pipeline import GroundingPipeline
from lang2ltl2_grounding.core.types import LiftedCommand, Translation
from semantic_map.core.model import Caption, Landmark, SemanticMap
from semantic_map.core.render_images import OBJECT_KINDS

__all__ = ["ABLATION_VARIANTS", "MapSteps", "MemoRecognizer", "MemoTranslator", "StepFactory"]

#: Landmark-text variants of the ablation: name -> (ranker text_mode, landmark data kept).
#: "both" is the system as shipped; "text" and "description" are the ranker's other text modes
#: (both still embed captions); "osm_only" drops every caption (the paper's OSM text only),
#: "captions_only" drops names and tags and embeds the captions alone (the paper's captions).
#: "drawn_captions" is an upper bound, not an offline result: the shipped texts plus, for each
#: image-only object, the caption a perfect remote captioner would write ("A red car on the
#: sidewalk."), made from the city builder's record of what it drew (the evaluation's truth),
#: so it measures what the category that no offline model reads is worth.
ABLATION_VARIANTS: dict[str, tuple[str, str]] = {
    "both": ("both", "all"),
    "text": ("text", "all"),
    "description": ("description", "all"),
    "osm_only": ("both", "no_captions"),
    "captions_only": ("text", "captions"),
    "drawn_captions": ("both", "drawn_captions"),
}
#: The source of the upper bound's captions (never a captioner's).
DRAWN_CAPTION_SOURCE = "oracle:builder-record"


class MemoRecognizer:
    """A recognizer that answers each command once (its answer or its refusal is kept).

    One per map, all sharing one loaded recognizer: ``names`` are the map's landmark names,
    handed to the shared recognizer (``use_landmark_names``) whenever another map's were in
    use, so each map's commands are tagged with its own gazetteer.
    """

    def __init__(self, recognizer: Any, names: tuple[str, ...] = (),
                 names_in_use: list[tuple[str, ...] | None] | None = None) -> None:
        self.recognizer = recognizer
        self.names = names
        #: The names the shared recognizer holds now (a cell shared by a factory's memos).
        self._names_in_use: list[tuple[str, ...] | None] = (
            names_in_use if names_in_use is not None else [None])
        self._answers: dict[str, LiftedCommand | GroundingError] = {}

    def answer(self, command: str) -> LiftedCommand | GroundingError:
        """Return the lifted command, or the GroundingError the recognizer raised."""
        if command not in self._answers:
            if self._names_in_use[0] is not self.names and hasattr(
                    self.recognizer, "use_landmark_names"):
                self.recognizer.use_landmark_names(self.names)
                self._names_in_use[0] = self.names
            try:
                self._answers[command] = self.recognizer.recognize(command)
            except GroundingError as error:
                self._answers[command] = error
        return self._answers[command]

    def recognize(self, command: str) -> LiftedCommand:
        """Return the lifted command (the pipeline's step protocol); raise its refusal."""
        answer = self.answer(command)
        if isinstance(answer, GroundingError):
            raise answer
        return answer


class MemoTranslator:
    """A translator that answers each lifted command once; :meth:`prefetch` batches them."""

    def __init__(self, translator: Any) -> None:
        self.translator = translator
        self._answers: dict[str, Translation | GroundingError] = {}

    def prefetch(self, lifted_commands: Iterable[str]) -> None:
        """Translate every new lifted command in one ``translate_batch`` call when there is one."""
        missing = list(dict.fromkeys(c for c in lifted_commands if c not in self._answers))
        if not missing:
            return
        batch = getattr(self.translator, "translate_batch", None)
        if batch is None:
            for command in missing:
                self.answer(command)
            return
        for command, result in zip(missing, batch(missing), strict=True):
            self._answers[command] = result

    def answer(self, lifted_command: str) -> Translation | GroundingError:
        """Return the translation, or the GroundingError the translator raised."""
        if lifted_command not in self._answers:
            try:
                self._answers[lifted_command] = self.translator.translate(lifted_command)
            except GroundingError as error:
                self._answers[lifted_command] = error
        return self._answers[lifted_command]

    def translate(self, lifted_command: str) -> Translation:
        """Return the translation (the pipeline's step protocol); raise its refusal."""
        answer = self.answer(lifted_command)
        if isinstance(answer, GroundingError):
            raise answer
        return answer


def _drawn_caption(facts: Any) -> Caption:
    """Return the caption a perfect captioner would give an object the builder drew."""
    words = f"{facts.colour} {OBJECT_KINDS[facts.object_kind]}"
    article = "An" if words[0] in "aeiou" else "A"
    return Caption(f"{article} {words} on the sidewalk.", DRAWN_CAPTION_SOURCE)


def _strip_landmarks(landmarks: Iterable[Landmark], kept: str,
                     drawn: dict[str, Any] | None = None) -> list[Landmark]:
    """Return the landmarks with only the data of an ablation variant (ids and places kept).

    ``drawn``: the builder's record per landmark id (``semantic_map.core.cities.drawn_facts``),
    read by the "drawn_captions" variant only.
    """
    if kept == "all":
        return list(landmarks)
    if kept == "drawn_captions":
        objects = {i: f for i, f in (drawn or {}).items() if f.image_kind == "object"}
        return [replace(lm, captions=(*lm.captions, _drawn_caption(objects[lm.id])))
                if lm.id in objects and not lm.name else lm for lm in landmarks]
    if kept == "no_captions":
        return [replace(landmark, captions=()) for landmark in landmarks]
    if kept == "captions":
        return [replace(landmark, name="", tags={}) for landmark in landmarks]
    raise ValueError(f"unknown landmark data variant {kept!r}")


@dataclass
class MapSteps:
    """Everything the harness runs over one map: the pipeline and its steps."""

    city: str
    semantic_map: SemanticMap
    pipeline: GroundingPipeline
    recognizer: MemoRecognizer
    translator: MemoTranslator
    _variant_rankers: dict[str, Any] = field(default_factory=dict)

    @property
    def ranker(self) -> Any:
        """Return the pipeline's landmark ranker (REG)."""
        return self.pipeline.ranker

    @property
    def grounder(self) -> Any:
        """Return the pipeline's spatial predicate grounder (SPG)."""
        return self.pipeline.grounder

    @property
    def embedder(self) -> Any:
        """Return the embedder the ranker uses (None for a ranker without one)."""
        return getattr(self.pipeline.ranker, "embedder", None)

    def variant_ranker(self, variant: str) -> Any:
        """Return the ranker of an ablation variant (built on first use, same embedder)."""
        if variant == "both":
            return self.ranker
        if variant not in self._variant_rankers:
            from lang2ltl2_grounding.core.embeddings import open_embedding_cache
            from lang2ltl2_grounding.core.reg import LandmarkRanker

            text_mode, kept = ABLATION_VARIANTS[variant]
            landmarks = _strip_landmarks(self.semantic_map.landmarks.values(), kept,
                                         _builder_record(self.city) if kept == "drawn_captions"
                                         else None)
            self._variant_rankers[variant] = LandmarkRanker(
                landmarks, self.embedder, map_name=self.semantic_map.name, text_mode=text_mode,
                cache=open_embedding_cache())
        return self._variant_rankers[variant]


    def variant_pipeline(self, variant: str) -> GroundingPipeline:
        """Return the pipeline with the variant's ranker as REG and as SPG's figure scorer.

        SPG's spatial search scores landmarks near the grounds with the ranker's texts, so an
        ablation variant must replace it there too, or the variant would still see the
        shipped texts through SPG.
        """
        ranker = self.variant_ranker(variant)
        pipeline = self.pipeline.with_map(ranker, self.pipeline.map_name)
        if variant != "both" and getattr(self.grounder, "scorer", None) is not None:
            grounder = copy.copy(self.grounder)
            grounder.scorer = ranker
            pipeline = replace(pipeline, grounder=grounder)
        return pipeline


def _builder_record(city: str) -> dict[str, Any]:
    """Return what the builder drew per landmark of ``city``; {} for a map it did not draw."""
    from semantic_map.core.cities import drawn_facts
    from semantic_map.core.errors import MapBuildError

    try:
        return drawn_facts(city)
    except MapBuildError:
        return {}


class StepFactory:
    """Builds :class:`MapSteps` per map through ``build_pipeline``, loading the models once."""

    def __init__(self, backends: Any = None, top_k: int = 10, max_distance_m: float = 50.0,
                 build: Callable[..., GroundingPipeline] | None = None,
                 spatial_search: bool = True, gazetteer: bool = True) -> None:
        self.backends = backends
        self.spatial_search = spatial_search
        self.gazetteer = gazetteer
        self.top_k = top_k
        self.max_distance_m = max_distance_m
        self._build = build
        self.recognizer: Any = None
        self.translator: MemoTranslator | None = None
        self._names_in_use: list[tuple[str, ...] | None] = [None]

    def steps(self, city: str, semantic_map: SemanticMap) -> MapSteps:
        """Return the steps over one map, sharing the first map's recognizer and translator."""
        from lang2ltl2_grounding.core.factory import build_pipeline

        build = self._build or build_pipeline
        options: dict[str, Any] = {} if self.spatial_search else {"spatial_search": False}
        pipeline = build(semantic_map, self.backends, top_k=self.top_k,
                         max_distance_m=self.max_distance_m, **options)
        if self.recognizer is None or self.translator is None:
            self.recognizer = pipeline.recognizer
            self.translator = MemoTranslator(pipeline.translator)
        names = tuple(landmark.name for landmark in semantic_map.landmarks.values()
                      if landmark.name and self.gazetteer)
        recognizer = MemoRecognizer(self.recognizer, names, self._names_in_use)
        pipeline = replace(pipeline, recognizer=recognizer, translator=self.translator)
        return MapSteps(city, semantic_map, pipeline, recognizer, self.translator)
