"""The remote SRER backend: an OpenAI-compatible chat model gives the spatial predicates.

As in the paper's SRER prompt (and its reference code's outputs), the model is asked for each
referring expression of the command with its spatial predicate, ``{relation: [figure,
grounds...]}``, and for the lifted command, here as one JSON object::

    {"referring_expressions": [
        {"expression": "the chair between the bakery and the bank", "relation": "between",
         "figure": "chair", "grounds": ["bakery", "bank"]},
        {"expression": "Panera Bread", "relation": "", "figure": "Panera Bread", "grounds": []}],
     "lifted_command": "visit a once, then go to b"}

The answer is validated against :class:`SrerAnswer` (a strict pydantic model: no missing or
extra key, no wrong type; its JSON schema is in the prompt) and then against the command:

- every expression is a substring of the command (case and spacing aside);
- a relation is a known phrasing (brought to its canonical name, ``"to the left side of"``
  -> ``"left of"``) or an unlisted phrase kept as written (SPG maps it to the most similar
  known relation, or refuses); it has one ground, two for ``between``; the figure may be
  empty ("the east of the station": a place, not an object there); figure and grounds are
  words of the expression; an expression without a relation has no grounds, and its figure
  is the whole expression (as the embedded backend gives it);
- the lifted command uses exactly the symbols ``a b c d h`` of the distinct expressions, in
  the list's order, and putting the expressions back for the symbols gives the command's
  words again.

An invalid answer is sent back once with the reason; a second invalid answer raises
:class:`~lang2ltl2_grounding.core.errors.RemoteBackendError` naming the problem. No rule parser
is involved: the predicates are the model's. A command with no referring expression, or with
more than five, is an UnsupportedCommandError, as with the embedded backend.
"""

from __future__ import annotations

import json
import re
from collections.abc import Sequence
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from lang2ltl2_grounding.core.commands import validate_command
from lang2ltl2_grounding.core.errors import RemoteBackendError, UnsupportedCommandError
from lang2ltl2_grounding.core.relations import RELATION_PHRASES, ground_count, lookup_relation
from lang2ltl2_grounding.core.remote_http import (
    DEFAULT_API_KEY_ENV,
    OpenAICompatibleClient,
    RemoteOptions,
)
from lang2ltl2_grounding.core.types import LIFTED_SYMBOLS, LiftedCommand, SpatialPredicate

__all__ = [
    "SYSTEM_PROMPT",
    "InvalidAnswerError",
    "RemoteSpatialReferenceRecognizer",
    "SrerAnswer",
    "SrerExpression",
    "predicates_from_answer",
]


class SrerExpression(BaseModel):
    """One referring expression and its spatial predicate, as the model writes it."""

    model_config = ConfigDict(extra="forbid", strict=True)

    expression: str = Field(min_length=1, description="copied exactly from the command")
    relation: str = Field(description="the spatial relation, '' when the expression names "
                                      "a landmark directly")
    figure: str = Field(description="what is to be found; the whole expression when there "
                                    "is no relation; '' for a place such as 'the east of X'")
    grounds: list[str] = Field(description="the reference landmarks: one, two for 'between', "
                                           "none without a relation")


class SrerAnswer(BaseModel):
    """The whole SRER answer: the expressions in order of appearance and the lifted command."""

    model_config = ConfigDict(extra="forbid", strict=True)

    referring_expressions: list[SrerExpression]
    lifted_command: str = Field(min_length=1, description="the command with each expression "
                                                          "replaced by its symbol")


class InvalidAnswerError(RemoteBackendError):
    """The model's answer is not the JSON asked for, or does not fit the command."""


_KNOWN_RELATIONS = sorted(set(RELATION_PHRASES.values()))

SYSTEM_PROMPT = f"""You find the spatial referring expressions in navigation commands for a \
robot, and lift the command.
A referring expression names one place or object: a landmark name ("Panera Bread"), a kind of \
place ("the supermarket"), an object ("the red bicycle"), or a spatial referring expression \
that locates one by others ("the red car to the right of the bakery", "the bench between the \
cafe and the bank"); a spatial referring expression is ONE expression: keep it whole.
For each distinct expression, in order of first appearance, give:
- "expression": the words exactly as written in the command;
- "relation": the spatial relation, written as one of: {", ".join(_KNOWN_RELATIONS)}; \
if none of them fits, the relation words as written; "" when the expression names a \
landmark directly;
- "figure": what is to be found, without a leading article ("red car"); the whole expression \
when there is no relation; "" when the expression names a place relative to a landmark, such \
as "the east of the station";
- "grounds": the reference landmarks without a leading article, one, or two for "between"; \
[] when there is no relation.
"lifted_command": the command with every mention of the i-th expression replaced by the \
i-th of the symbols {", ".join(LIFTED_SYMBOLS)}; elsewhere write the article "a" as "an". \
At most {len(LIFTED_SYMBOLS)} distinct expressions. Verbs and temporal words are not part of \
an expression.
Answer with one JSON object only, matching this JSON schema:
{json.dumps(SrerAnswer.model_json_schema(), separators=(",", ":"))}"""

_EXAMPLES: tuple[tuple[str, dict[str, Any]], ...] = (
    (
        "go to Panera Bread and then the supermarket, and always avoid Happy Lamb Hot Pot",
        {"referring_expressions": [
            {"expression": "Panera Bread", "relation": "", "figure": "Panera Bread",
             "grounds": []},
            {"expression": "the supermarket", "relation": "", "figure": "the supermarket",
             "grounds": []},
            {"expression": "Happy Lamb Hot Pot", "relation": "", "figure": "Happy Lamb Hot Pot",
             "grounds": []}],
         "lifted_command": "go to a and then b, and always avoid c"},
    ),
    (
        "take a left and visit the red car to the right of the bakery at most twice, never go "
        "to the bakery",
        {"referring_expressions": [
            {"expression": "the red car to the right of the bakery", "relation": "right of",
             "figure": "red car", "grounds": ["bakery"]},
            {"expression": "the bakery", "relation": "", "figure": "the bakery", "grounds": []}],
         "lifted_command": "take an left and visit a at most twice, never go to b"},
    ),
    (
        "stay at the bench between the cafe and the bank until you reach the east of the "
        "station, then go back to the bench between the cafe and the bank",
        {"referring_expressions": [
            {"expression": "the bench between the cafe and the bank", "relation": "between",
             "figure": "bench", "grounds": ["cafe", "bank"]},
            {"expression": "the east of the station", "relation": "east of", "figure": "",
             "grounds": ["station"]}],
         "lifted_command": "stay at a until you reach b, then go back to a"},
    ),
)

_ARTICLES = ("the", "a", "an")
_WORD = re.compile(r"[0-9a-z]+")
_SYMBOL_TOKEN = re.compile(r"(?<![\w'-])(" + "|".join(LIFTED_SYMBOLS) + r")(?![\w'-])")


def _squeeze(text: str) -> str:
    return " ".join(text.split())


def _without_article(phrase: str) -> str:
    words = _squeeze(phrase).split(" ")
    if len(words) > 1 and words[0].lower() in _ARTICLES:
        words = words[1:]
    return " ".join(words)


def _expression_key(expression: str) -> str:
    """Return the identity of an expression for symbol sharing: lower case, no article."""
    return _without_article(expression).lower()


def _words(text: str) -> list[str]:
    """Lower-case words of ``text``, the article "an" read as "a" (the lifting writes "an")."""
    return ["a" if word == "an" else word for word in _WORD.findall(text.lower())]


def _contains_words(outer: str, inner: str) -> bool:
    """Whether the words of ``inner`` occur, consecutively, among the words of ``outer``."""
    needle, haystack = _words(inner), _words(outer)
    return bool(needle) and any(
        haystack[i:i + len(needle)] == needle for i in range(len(haystack) - len(needle) + 1))


def _parse_json(answer: str) -> SrerAnswer:
    """Decode the model's answer (code fences and text around the object tolerated)."""
    text = answer.strip()
    fenced = re.search(r"```(?:json)?\s*(.*?)```", text, re.DOTALL)
    if fenced:
        text = fenced.group(1).strip()
    start, end = text.find("{"), text.rfind("}")
    if start < 0 or end < start:
        raise InvalidAnswerError("the answer holds no JSON object")
    try:
        decoded = json.loads(text[start:end + 1])
    except json.JSONDecodeError as error:
        raise InvalidAnswerError(f"the answer is not valid JSON ({error.msg} at character "
                                 f"{error.pos})") from error
    try:
        return SrerAnswer.model_validate(decoded)
    except ValidationError as error:
        problems = "; ".join(
            f"{'.'.join(str(part) for part in problem['loc']) or 'the object'}: "
            f"{problem['msg']}" for problem in error.errors()[:5])
        raise InvalidAnswerError(f"the JSON does not match the schema ({problems})") from error


def _predicate(item: SrerExpression, symbol: str, command: str) -> SpatialPredicate:
    """Check one expression of the answer against the command; return its predicate."""
    expression = _squeeze(item.expression).strip(" ,;:.")
    if not _contains_words(command, expression):
        raise InvalidAnswerError(f"the expression {item.expression!r} is not in the command")
    relation_written = _squeeze(item.relation).lower()
    grounds = tuple(_without_article(ground) for ground in item.grounds)
    if not relation_written:
        if grounds:
            raise InvalidAnswerError(f"{item.expression!r} has grounds {list(item.grounds)} "
                                     "but no relation")
        return SpatialPredicate(symbol=symbol, expression=expression, figure=expression)
    relation = lookup_relation(relation_written) or relation_written
    known = relation in _KNOWN_RELATIONS
    expected = (ground_count(relation),) if known else (1, 2)
    if len(grounds) not in expected:
        raise InvalidAnswerError(
            f"{item.expression!r}: the relation {relation!r} takes {expected[0]} ground(s), the "
            f"answer gives {len(grounds)}")
    figure = _without_article(item.figure)
    if figure.lower() in _ARTICLES:
        figure = ""
    for part in (figure, *grounds):
        if part and not _contains_words(expression, part):
            raise InvalidAnswerError(f"{part!r} is not a part of the expression "
                                     f"{item.expression!r}")
    if any(not ground for ground in grounds):
        raise InvalidAnswerError(f"{item.expression!r} has an empty ground")
    return SpatialPredicate(symbol=symbol, expression=expression, relation=relation,
                            figure=figure, grounds=grounds)


def predicates_from_answer(answer: str, command: str) -> LiftedCommand:
    """Return the lifted command and predicates of a model answer for ``command``.

    Raises InvalidAnswerError (the reason, to send back to the model) when the answer does not
    match the schema or the command, and UnsupportedCommandError when the command names no
    landmark or more than five.
    """
    parsed = _parse_json(answer)
    predicates: list[SpatialPredicate] = []
    by_key: dict[str, SpatialPredicate] = {}
    for item in parsed.referring_expressions:
        key = _expression_key(item.expression)
        if key in by_key:
            continue  # the same expression listed for each of its mentions
        if len(by_key) == len(LIFTED_SYMBOLS):
            names = ", ".join(repr(e.expression) for e in parsed.referring_expressions)
            raise UnsupportedCommandError(
                f"the command names more than {len(LIFTED_SYMBOLS)} places ({names}); "
                f"Lang2LTL's symbol set has {len(LIFTED_SYMBOLS)}: split it into several "
                "commands")
        predicate = _predicate(item, LIFTED_SYMBOLS[len(by_key)], command)
        by_key[key] = predicate
        predicates.append(predicate)
    if not predicates:
        raise UnsupportedCommandError(
            f"found no landmark or object to go to or avoid in {command!r}; name the places "
            "of the map the robot should visit or avoid, e.g. 'go to the bakery and then the "
            "red car near the bank'")
    lifted = _squeeze(parsed.lifted_command)
    symbols = {predicate.symbol: predicate for predicate in predicates}
    used = _SYMBOL_TOKEN.findall(lifted)
    missing = [symbol for symbol in symbols if symbol not in used]
    extra = sorted(set(used) - set(symbols))
    if missing or extra:
        details = [f"it leaves out {', '.join(missing)}"] if missing else []
        if extra:
            details.append(f"it uses {', '.join(extra)}, which stands for no expression "
                           "(write the article 'a' as 'an')")
        raise InvalidAnswerError(f"the lifted command {lifted!r} does not match the "
                                 f"expressions: {'; '.join(details)}")
    restored = _SYMBOL_TOKEN.sub(lambda match: symbols[match.group(1)].expression, lifted)
    if _words(restored) != _words(command):
        raise InvalidAnswerError(
            f"the lifted command {lifted!r} with its expressions put back reads {restored!r}, "
            "not the command; replace only the expressions by their symbols")
    return LiftedCommand(command=command, lifted_command=_in_first_appearance_order(lifted),
                         predicates=tuple(_reordered(predicates, used)))


def _in_first_appearance_order(lifted: str) -> str:
    """Rename the symbols so that they appear as a, b, c, ... (Lang2LTL's order)."""
    order: dict[str, str] = {}
    for symbol in _SYMBOL_TOKEN.findall(lifted):
        order.setdefault(symbol, LIFTED_SYMBOLS[len(order)])
    return _SYMBOL_TOKEN.sub(lambda match: order[match.group(1)], lifted)


def _reordered(
    predicates: Sequence[SpatialPredicate], used: Sequence[str]
) -> list[SpatialPredicate]:
    """Return the predicates in the lifted command's order of first appearance, renamed."""
    by_symbol = {predicate.symbol: predicate for predicate in predicates}
    first = list(dict.fromkeys(used))
    return [SpatialPredicate(LIFTED_SYMBOLS[index], by_symbol[symbol].expression,
                             by_symbol[symbol].relation, by_symbol[symbol].figure,
                             by_symbol[symbol].grounds)
            for index, symbol in enumerate(first)]


def build_messages(command: str) -> list[dict[str, str]]:
    """Return the chat messages: the instructions, the worked examples, then the command."""
    messages = [{"role": "system", "content": SYSTEM_PROMPT}]
    for example, answer in _EXAMPLES:
        messages.append({"role": "user", "content": example})
        messages.append({"role": "assistant", "content": json.dumps(answer)})
    messages.append({"role": "user", "content": command})
    return messages


class RemoteSpatialReferenceRecognizer:
    """SRER through an OpenAI-compatible chat completions server.

    Args:
        base_url: API root, e.g. ``https://api.openai.com/v1`` or ``http://127.0.0.1:8000/v1``.
        model: chat model name.
        api_key_env: environment variable holding the key.
        timeout_s, max_retries, backoff_s: the HTTP policy.
        client: a ready client (tests inject one with a fake transport).

    """

    def __init__(
        self,
        base_url: str = "",
        model: str = "",
        api_key_env: str = DEFAULT_API_KEY_ENV,
        timeout_s: float = 30.0,
        max_retries: int = 3,
        backoff_s: float = 1.0,
        client: OpenAICompatibleClient | None = None,
    ) -> None:
        self.client = client or OpenAICompatibleClient(
            RemoteOptions(base_url, model, api_key_env, timeout_s, max_retries, backoff_s)
        )

    def use_landmark_names(self, names: Sequence[str]) -> None:
        """Accept the map's landmark names, as the embedded backend does; unused here.

        The chat model reads proper names from the command itself (the embedded tagger needs
        the gazetteer for that), and sending a city's names with every request would cost
        more than it helps.
        """
        del names

    def recognize(self, command: str) -> LiftedCommand:
        """Return the lifted command and one spatial predicate per symbol, from the model.

        Raises InvalidCommandError and UnsupportedCommandError as the embedded backend does,
        and RemoteBackendError when the server fails or the model answers invalidly twice.
        """
        text = validate_command(command)
        messages = build_messages(text)
        answer = self.client.chat(messages, temperature=0)
        try:
            return self._read(answer, text)
        except InvalidAnswerError as first_error:
            messages = [
                *messages,
                {"role": "assistant", "content": answer},
                {"role": "user", "content": f"That answer is invalid: {first_error}. Reply with "
                 "the corrected JSON object only."},
            ]
        try:
            return self._read(self.client.chat(messages, temperature=0), text)
        except InvalidAnswerError as error:
            model = self.client.options.model
            raise InvalidAnswerError(self.client.redact(
                f"the remote SRER model ({model!r}) gave no valid answer for {text!r} in two "
                f"tries: {error}; use a model that follows instructions, or the embedded "
                "backend")) from error

    def _read(self, answer: str, command: str) -> LiftedCommand:
        """:func:`predicates_from_answer`, with the key redacted from a refusal's quotes."""
        try:
            return predicates_from_answer(answer, command)
        except UnsupportedCommandError as error:
            raise UnsupportedCommandError(self.client.redact(str(error))) from error
