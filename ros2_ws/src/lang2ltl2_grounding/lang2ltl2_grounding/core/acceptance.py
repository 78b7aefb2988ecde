r"""Acceptance: a command becomes a task only when the system can stand behind each part of it.

The pipeline (:class:`~lang2ltl2_grounding.core.pipeline.GroundingPipeline`) asks an
:class:`AcceptancePolicy` at each step, and a part that fails refuses the whole command with a
:class:`~lang2ltl2_grounding.core.errors.CommandRefusedError` naming that part:

- **the referring expressions** (after SRER): each is a phrase of the command, made of words,
  not of stray symbols (``{``, ``\\``, ``"}``, control characters, emoji...);
- **the task** (after lifting): the lifted command says what to do, with a verb outside the
  referring expressions ("go to a", "a must be avoided", "keep visiting a"). Words of the
  spatial relations ("near", "left", "right", "close") never count as that verb, since they
  also name places, nor do identifiers ("red_bicycle") and keys of data ("command: a"). Word
  soup ("once always then a twice") has none and is refused; so are telegraphic commands
  without any verb ("a then b"), the price of refusing soup (0.8% of the LT training rows;
  the calibration below lists them). Outside the places the command holds no characters that
  structure data or code (``{ } [ ] \\ | = < >`` but for arrows), symbols or control
  characters;
- **the translation** (after LT): the translator's confidence clears
  ``min_translation_confidence``;
- **each grounding** (after REG and SPG): the best landmark of every phrase, and the chosen
  landmark of every symbol, score at least ``min_grounding_similarity``. A symbol grounded
  through a relation scores the product of its figure's and its grounds' similarities
  (:mod:`.spg`); it is compared as their geometric mean, the similarity per phrase.

The thresholds' defaults are calibrated on held-out data by
``python -m lang2ltl2_eval.acceptance_calibration`` (the LT validation split; the REG/SPG scores
on maps the false-refusal measurement does not use). Whether a word is a verb comes from
lemminflect's English lexicon (no model).

The accepted result's ``confidence`` is the lowest of its parts' confidences (the
translator's, each phrase's and grounding's similarity) and ``weakest_part`` names that part.
"""

from __future__ import annotations

import re
import unicodedata
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from functools import lru_cache

from lang2ltl2_grounding.core.errors import CommandRefusedError
from lang2ltl2_grounding.core.lt.text import COMMAND_SYMBOLS, tokenize
from lang2ltl2_grounding.core.relations import RELATION_PHRASES, RELATIONS
from lang2ltl2_grounding.core.types import (
    Candidate,
    LiftedCommand,
    SpatialPredicate,
    SymbolGrounding,
    Translation,
)

__all__ = [
    "DEFAULT_MIN_GROUNDING_SIMILARITY",
    "DEFAULT_MIN_TRANSLATION_CONFIDENCE",
    "ACCEPT_ALL",
    "PHRASE_PUNCTUATION",
    "AcceptancePolicy",
    "Part",
    "command_verbs",
    "is_verb",
    "names_with_symbols",
    "stray_characters",
    "weakest",
]

#: Below this translator confidence a command is refused. Calibrated on the LT validation split
#: (``lang2ltl2_eval.acceptance_calibration``): the 0.1st percentile of the confidences of right
#: answers, rounded down.
DEFAULT_MIN_TRANSLATION_CONFIDENCE = 0.84
#: Below this similarity a phrase's best landmark, or a symbol's chosen one, is no grounding the
#: system stands behind. ``lang2ltl2_eval.acceptance_calibration`` prints the 0.1st percentile
#: of the similarities of right groundings on held-out maps, and what this default refuses; it
#: moves with REG's embedder and landmark texts (0.44 with those of commit bb5c109, 0.28 with
#: the image-only landmarks and embeddings then in progress). The default is REG's own
#: ``min_similarity``, between the two: recalibrate when REG's texts or model change.
DEFAULT_MIN_GROUNDING_SIMILARITY = 0.35
#: Punctuation a referring expression may hold besides letters, digits, marks and spaces: what
#: real place names hold ("McDonald's", "Ben & Jerry's", "St. Paul", "7-Eleven", "Gate #3",
#: "Stop@Station", "Headlines!", "Sushibar+wine", "Which Wich?", "Rivoli (Jardin)") and
#: landmark ids ("red_bicycle"). The characters that structure data and code (quotes, colons,
#: semicolons, braces, square and angle brackets, backslashes, "|", "=", "`", "$", "%", "*")
#: are stray, as are other symbols (emoji) and control characters.
PHRASE_PUNCTUATION = frozenset("'\u2019-.,&/#()@!+?_")
#: Words of the spatial relations: they name places ("the cafe near the bank"), never the task.
_RELATION_WORDS = frozenset(
    word for phrase in (*RELATIONS, *RELATION_PHRASES) for word in re.findall(r"[a-z]+", phrase))
#: Function words that the lexicon also knows as verbs, whose verb reading ("to while away",
#: "to still") no navigation command uses: as verbs they would let word soup pass.
_FUNCTION_HOMOGRAPHS = frozenset("while like still even well further last since yet".split())
#: Identifiers ("red_bicycle", "w_start") hold no verb of the command, whatever their words,
#: and neither do the keys of data ("command: a", "- task: a"): a word and a colon.
_NO_VERB_HERE = re.compile(r"\w*_\w*|\b[^\W\d_]+:(?!\S)")
#: Arrows read as "then" ("a -> b", "a => b", "a \u2192 b"): no stray characters.
_ARROWS = re.compile(r"-+>|=+>|<-+")
#: Characters that structure data or code, never a sentence, outside the places.
_DATA_CHARACTERS = frozenset("{}[]\\|`^~=<>$%*")
#: Character classes a lifted command may hold: letters, marks, digits, punctuation, spaces and
#: math signs ("a + b", arrows); not other symbols (emoji, currency) nor control characters.
_COMMAND_CATEGORIES = ("L", "M", "N", "P", "Z", "Sm")


@lru_cache(maxsize=8192)
def is_verb(word: str) -> bool:
    """Return whether lemminflect's English lexicon knows ``word`` (lower case) as a verb form.

    Auxiliaries and modals count ("a must be avoided"); words of the spatial relations and
    function words with a rare verb reading ("while") never do.
    """
    if word in _RELATION_WORDS or word in _FUNCTION_HOMOGRAPHS or word in COMMAND_SYMBOLS:
        return False
    from lemminflect import getAllLemmas

    return bool(getAllLemmas(word, upos="VERB") or getAllLemmas(word, upos="AUX"))


def command_verbs(lifted_command: str) -> list[str]:
    """Return the verbs of a lifted command (its words outside the symbols), in order.

    Identifiers ("red_bicycle") and keys of data ("command: a") are skipped: they say nothing
    to do.
    """
    words = tokenize(_NO_VERB_HERE.sub(" ", lifted_command))
    return [token for token in words if is_verb(token)]


def stray_characters(text: str, allowed: frozenset[str] = PHRASE_PUNCTUATION) -> list[str]:
    """Return the characters of ``text`` that no word holds, each once, in order.

    Letters, combining marks, digits and spaces belong to words; of punctuation only
    ``allowed`` does. Symbols (``$ + < = > ^ | ~``, emoji), brackets, quotes, backslashes and
    control or unassigned characters are stray.
    """
    found: dict[str, None] = {}
    for character in text:
        category = unicodedata.category(character)
        if category[0] in "LMN" or character == " " or character in allowed:
            continue
        found[character] = None
    return list(found)


def names_with_symbols(names: Iterable[str]) -> tuple[str, ...]:
    """Return the names that hold characters :func:`stray_characters` would call stray."""
    return tuple(sorted({name for name in names if stray_characters(name)}))


def _without_names(expression: str, names: Sequence[str]) -> str:
    """Return ``expression`` with every landmark name in it (letter case aside) blanked out."""
    folded = expression.casefold()
    for name in names:
        key = name.casefold()
        if key and key in folded:
            folded = folded.replace(key, " ")
    return folded


def _shown(characters: Sequence[str]) -> str:
    return " ".join(repr(character) for character in characters[:5])


def _squeezed(text: str) -> str:
    return " ".join(text.lower().split())


@dataclass(frozen=True)
class Part:
    """One part of a grounding the system stands behind, with its confidence in [0, 1]."""

    name: str
    confidence: float


@dataclass(frozen=True)
class AcceptancePolicy:
    """What a command must show to be accepted (thresholds: node parameters of ``grounding``).

    ``require_verb`` and ``require_word_phrases`` turn the task and the phrase checks off
    (False); thresholds of 0 accept any confidence. Each ``check_*`` method raises
    CommandRefusedError naming the failing part, or returns the parts it scored.
    """

    min_translation_confidence: float = DEFAULT_MIN_TRANSLATION_CONFIDENCE
    min_grounding_similarity: float = DEFAULT_MIN_GROUNDING_SIMILARITY
    require_verb: bool = True
    require_word_phrases: bool = True

    def __post_init__(self) -> None:
        for name in ("min_translation_confidence", "min_grounding_similarity"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise ValueError(f"{name} must lie in [0, 1], not {value!r}")

    def check_lifted(self, lifted: LiftedCommand,
                     landmark_names: Sequence[str] = ()) -> None:
        """Refuse a command whose phrases are not words of it, or whose lifted form has no verb.

        ``landmark_names``: the map's names; the characters of a name found in a phrase are
        never stray (a shop is called 'Emporio "U"', another 'T`UOMO Menswear').
        """
        if self.require_word_phrases:
            command = _squeezed(lifted.command)
            for predicate in lifted.predicates:
                self._check_phrase(predicate, command, landmark_names)
        if not self.require_verb:
            return
        text = _ARROWS.sub(" ", lifted.lifted_command)
        stray = [character for character in stray_characters(text, frozenset())
                 if character in _DATA_CHARACTERS
                 or not unicodedata.category(character).startswith(_COMMAND_CATEGORIES)]
        if stray:
            raise CommandRefusedError(
                f"the command holds characters that are no part of a sentence ({_shown(stray)}) "
                f"outside its places; send the command as plain words, e.g. 'go to the bakery'",
                weakest_part="task")
        if not command_verbs(lifted.lifted_command):
            raise CommandRefusedError(
                f"the command does not say what to do: {lifted.lifted_command!r} (its places "
                "replaced by letters) has no verb; say it as an instruction, e.g. 'go to the "
                "bakery, then the bank' or 'visit the cafe and always avoid the park'",
                weakest_part="task")

    @staticmethod
    def _check_phrase(predicate: SpatialPredicate, command: str,
                      landmark_names: Sequence[str] = ()) -> None:
        expression = predicate.expression
        part = f"referring expression {expression!r}"
        if _squeezed(expression) not in command:
            raise CommandRefusedError(
                f"the place {expression!r} is not a phrase of the command; the recognizer made it "
                "up: name the places as they are called, e.g. 'go to the bakery'",
                weakest_part=part)
        stray = stray_characters(_without_names(expression, landmark_names))
        if stray:
            raise CommandRefusedError(
                f"the place {expression!r} holds stray symbols ({_shown(stray)}), not only words; "
                "name each place in plain words, e.g. 'the bakery near the bank'",
                weakest_part=part)
        if not any(character.isalpha() for character in expression):
            raise CommandRefusedError(
                f"the place {expression!r} has no word in it; name the place, e.g. 'the bakery'",
                weakest_part=part)

    def check_translation(self, lifted: LiftedCommand, translation: Translation) -> Part:
        """Refuse a translation below ``min_translation_confidence``; return its part."""
        part = Part("translation", float(translation.confidence))
        if part.confidence < self.min_translation_confidence:
            raise CommandRefusedError(
                f"the system is not sure what {lifted.command!r} asks for (translation "
                f"confidence {part.confidence:.2f} < {self.min_translation_confidence:.2f}); "
                "rephrase it with the usual patterns: 'go to X, then Y', 'visit X and always "
                "avoid Y', 'visit X at most twice'", weakest_part=part.name,
                confidence=part.confidence)
        return part

    def check_phrases(self, phrases: Sequence[str], ranked: Sequence[Sequence[Candidate]]
                      ) -> list[Part]:
        """Refuse when a phrase's best landmark scores below the floor; return their parts."""
        parts = []
        for phrase, candidates in zip(phrases, ranked, strict=True):
            best = max((float(candidate.score) for candidate in candidates), default=0.0)
            part = Part(f"grounding of {phrase!r}", best)
            if best < self.min_grounding_similarity:
                closest = candidates[0].landmark_id if candidates else "none"
                raise CommandRefusedError(
                    f"no landmark of the map matches {phrase!r} well enough (best: {closest}, "
                    f"similarity {best:.2f} < {self.min_grounding_similarity:.2f}); name the "
                    "place as the map does, by its name or kind", weakest_part=part.name,
                    confidence=best)
            parts.append(part)
        return parts

    def check_groundings(self, predicates: Sequence[SpatialPredicate],
                         groundings: Sequence[SymbolGrounding]) -> list[Part]:
        """Refuse when a symbol's chosen landmark scores below the floor; return their parts.

        A relation's score is the product of its phrases' similarities; it is compared as
        their geometric mean.
        """
        parts = []
        for predicate, grounding in zip(predicates, groundings, strict=True):
            phrases = 1 + len(predicate.grounds) if predicate.relation else 1
            similarity = max(float(grounding.score), 0.0) ** (1.0 / phrases)
            part = Part(f"grounding of {grounding.expression!r}", similarity)
            if similarity < self.min_grounding_similarity:
                raise CommandRefusedError(
                    f"{grounding.expression!r} grounds only weakly to {grounding.landmark_id} "
                    f"(similarity {similarity:.2f} < {self.min_grounding_similarity:.2f}); "
                    "name the place and its reference as the map does", weakest_part=part.name,
                    confidence=similarity)
            parts.append(part)
        return parts


#: A policy that accepts every command the steps can ground (the checks off): for comparisons.
ACCEPT_ALL = AcceptancePolicy(min_translation_confidence=0.0, min_grounding_similarity=0.0,
                              require_verb=False, require_word_phrases=False)


def weakest(parts: Sequence[Part]) -> Part:
    """Return the part with the lowest confidence (the first of equals); a full one if none."""
    return min(parts, key=lambda part: part.confidence, default=Part("", 1.0))
