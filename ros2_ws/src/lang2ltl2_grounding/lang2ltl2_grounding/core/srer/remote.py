"""The remote SRER backend: an OpenAI-compatible chat model finds the referring expressions.

The model is asked for the referring expressions as exact substrings of the command (JSON);
they are located in the command, then lifted and parsed by the same deterministic code as the
embedded backend's, so both backends give predicates of the same form.
"""

from __future__ import annotations

import json
import re

from lang2ltl2_grounding.core.errors import RemoteBackendError
from lang2ltl2_grounding.core.remote_http import (
    DEFAULT_API_KEY_ENV,
    OpenAICompatibleClient,
    RemoteOptions,
)
from lang2ltl2_grounding.core.srer.lifting import lift, validate_command
from lang2ltl2_grounding.core.types import LiftedCommand

__all__ = ["SYSTEM_PROMPT", "RemoteSpatialReferenceRecognizer", "parse_expression_list"]

SYSTEM_PROMPT = """You find the referring expressions in navigation commands for a robot.
A referring expression names one place or object: a landmark name ("Panera Bread"), a kind of
place ("the supermarket"), an object ("the red bicycle"), or a spatial referring expression
that locates one by others ("the red car to the right of the bakery", "the bench between the
cafe and the bank"); a spatial referring expression is ONE expression, keep it whole.
Copy every expression exactly as it is written in the command, in order of appearance; list
an expression mentioned several times once per mention. Do not include verbs or temporal words.
Answer with JSON only: {"expressions": ["...", "..."]}."""

_EXAMPLES = (
    (
        "go to Panera Bread and then the supermarket, and always avoid Happy Lamb Hot Pot",
        ["Panera Bread", "the supermarket", "Happy Lamb Hot Pot"],
    ),
    (
        "visit the red car to the right of the bakery at most twice, never go to the bakery",
        ["the red car to the right of the bakery", "the bakery"],
    ),
)


def parse_expression_list(answer: str) -> list[str]:
    """Return the expressions of the model's JSON answer (code fences tolerated)."""
    text = answer.strip()
    fenced = re.search(r"```(?:json)?\s*(.*?)```", text, re.DOTALL)
    if fenced:
        text = fenced.group(1)
    start, end = text.find("{"), text.rfind("}")
    try:
        decoded = json.loads(text[start: end + 1] if start >= 0 <= end else text)
    except json.JSONDecodeError as error:
        raise RemoteBackendError(
            f"the remote SRER model answered {answer[:120]!r}, not the JSON asked for; use a "
            "model that follows instructions, or the embedded backend"
        ) from error
    expressions = decoded.get("expressions") if isinstance(decoded, dict) else decoded
    if not isinstance(expressions, list) or not all(isinstance(e, str) for e in expressions):
        raise RemoteBackendError(
            "the remote SRER answer has no list of strings under 'expressions'; use a model "
            "that follows instructions, or the embedded backend"
        )
    return [e for e in expressions if e.strip()]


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

    def find_expressions(self, command: str) -> list[tuple[int, int]]:
        """Return the character spans of the REs the model lists, located in ``command``."""
        messages = [{"role": "system", "content": SYSTEM_PROMPT}]
        for example, expressions in _EXAMPLES:
            messages.append({"role": "user", "content": example})
            messages.append({"role": "assistant",
                             "content": json.dumps({"expressions": expressions})})
        messages.append({"role": "user", "content": command})
        answer = self.client.chat(messages, temperature=0)
        lowered = command.lower()
        spans: list[tuple[int, int]] = []
        cursor = 0
        for expression in parse_expression_list(answer):
            needle = " ".join(expression.split()).lower()
            start = lowered.find(needle, cursor)
            if start < 0:
                start = lowered.find(needle)
            if start < 0:
                raise RemoteBackendError(
                    f"the remote SRER model returned {expression!r}, which is not in the "
                    f"command {command!r}; retry, use a stronger model, or the embedded backend"
                )
            spans.append((start, start + len(needle)))
            cursor = start + len(needle)
        return spans

    def recognize(self, command: str) -> LiftedCommand:
        """Return the lifted command and one spatial predicate per symbol."""
        text = validate_command(command)
        return lift(text, self.find_expressions(text))
