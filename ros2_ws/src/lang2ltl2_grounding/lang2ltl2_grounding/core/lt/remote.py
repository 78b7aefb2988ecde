"""Remote LT backend: retrieval-augmented prompting of an OpenAI-compatible chat API.

As in Lang2LTL's GPT-4 baseline: the ``k`` training commands most similar to the lifted command
(sentence-embedding cosine, ``retrieval.py``) are given as in-context examples with their
formulas in Spot infix; the answer is parsed and checked with Spot (through
``lang2ltl2_ltl.spot_adapter``): it must parse and use only the command's symbols. An invalid
answer is sent back once with the reason; a second invalid answer raises RemoteTranslationError.

HTTP goes through the package's shared standard-library client (``core/remote_http.py``):
timeouts per request, retries with exponential backoff on HTTP 429 and 5xx, connection errors
and timeouts; other HTTP errors fail at once. The API key is read from the environment variable
named by ``api_key_env`` (no Authorization header is sent when it is unset, which local servers
such as vLLM, Ollama or llama.cpp accept); its value is redacted from every error message, the
model's quoted answers included.
"""

from __future__ import annotations

import re
import time
from collections.abc import Callable, Sequence
from typing import Any, Protocol

from lang2ltl2_ltl.errors import FormulaError
from lang2ltl2_ltl.spot_adapter import atomic_propositions, normalize

from lang2ltl2_grounding.core.errors import RemoteBackendError, TranslationError
from lang2ltl2_grounding.core.lt.lifted_dataset import Example
from lang2ltl2_grounding.core.lt.text import check_lifted_command, command_symbols, tokenize
from lang2ltl2_grounding.core.remote_http import OpenAICompatibleClient, RemoteOptions
from lang2ltl2_grounding.core.types import Translation

__all__ = [
    "RemoteTranslationError",
    "RemoteTranslator",
    "build_messages",
    "parse_answer",
]

SYSTEM_PROMPT = (
    "You translate robot commands into linear temporal logic (LTL). In a lifted command each "
    "place is replaced by a single letter, usually one of a, b, c, d, h. Answer with exactly "
    "one LTL formula in Spot infix syntax (operators F G X U W M R ! & | -> <->, parentheses) "
    "that uses only the symbols of the command, on a single line, with no explanation."
)


class RemoteTranslationError(RemoteBackendError, TranslationError):
    """The remote backend failed (network, HTTP status) or gave no valid formula."""


class Retriever(Protocol):
    """Anything with ``nearest`` like ``RetrievalTranslator``."""

    def nearest(self, commands: Sequence[str], k: int = 1) -> list[list[tuple[Example, float]]]:
        """Return the k most similar examples per command."""


def build_messages(command: str, examples: Sequence[Example]) -> list[dict[str, str]]:
    """Return the chat messages: the instructions, the examples, then the command."""
    shots = "\n\n".join(f"Command: {e.utterance}\nLTL: {e.infix}" for e in examples)
    return [
        {"role": "system", "content": SYSTEM_PROMPT},
        {"role": "user", "content": f"{shots}\n\nCommand: {command}\nLTL:"},
    ]


def parse_answer(answer: str, command: str) -> str:
    """Extract and check the formula of a chat answer; return it as Spot prints it.

    Raises RemoteTranslationError when there is no formula, Spot cannot parse it, or it uses a
    symbol that is not in the command.
    """
    text = re.sub(r"```[a-zA-Z]*", "", answer or "").replace("```", "").strip()
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    labelled = [line for line in lines if line.lower().startswith("ltl:")]
    candidate = (labelled[-1][4:] if labelled else (lines[0] if lines else "")).strip()
    candidate = candidate.strip(" `'\".;")
    if not candidate:
        raise RemoteTranslationError(f"the remote model gave an empty answer for {command!r}")
    try:
        formula = normalize(candidate)
        used = set(atomic_propositions(formula))
    except FormulaError as error:
        raise RemoteTranslationError(
            f"the remote model's answer {candidate!r} is not a Spot formula: {error}"
        ) from error
    allowed = set(command_symbols(tokenize(command)))
    extra = sorted(used - allowed)
    if extra:
        raise RemoteTranslationError(
            f"the remote model's answer {candidate!r} uses {', '.join(extra)}, which the command "
            f"{command!r} does not mention (allowed: {', '.join(sorted(allowed))})"
        )
    return formula


class RemoteTranslator:
    """LT through an OpenAI-compatible ``/chat/completions`` endpoint."""

    def __init__(
        self,
        base_url: str = "",
        model: str = "",
        api_key_env: str = "OPENAI_API_KEY",
        timeout_s: float = 30.0,
        max_retries: int = 3,
        backoff_s: float = 1.0,
        k: int = 8,
        retriever: Retriever | None = None,
        examples: Sequence[Example] | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        """Configure the endpoint; the retriever (MiniLM over the dataset) loads lazily.

        ``examples`` are the pool of in-context examples (default: the whole lifted dataset);
        ``retriever`` overrides the embedding retrieval (tests use a cheap one).
        """
        if not base_url:
            raise RemoteTranslationError("the remote LT backend needs a base_url, e.g. "
                                         "http://127.0.0.1:8000/v1")
        self.base_url = base_url.rstrip("/")
        self.model = model
        self.api_key_env = api_key_env
        self.timeout_s = float(timeout_s)
        self.max_retries = int(max_retries)
        self.k = int(k)
        try:
            self._client = OpenAICompatibleClient(
                RemoteOptions(base_url=self.base_url, model=model, api_key_env=api_key_env,
                              timeout_s=self.timeout_s, max_retries=self.max_retries,
                              backoff_s=float(backoff_s)),
                sleep=sleep,
            )
        except RemoteBackendError as error:
            raise RemoteTranslationError(str(error)) from error
        self._retriever = retriever
        self._examples = examples

    @property
    def retriever(self) -> Retriever:
        """The example retriever (created on first use)."""
        if self._retriever is None:
            from lang2ltl2_grounding.core.lt.lifted_dataset import load_dataset
            from lang2ltl2_grounding.core.lt.retrieval import RetrievalTranslator

            pool = self._examples or load_dataset()
            unique = list({example.utterance: example for example in pool}.values())
            self._retriever = RetrievalTranslator(unique)  # no duplicate in-context examples
        return self._retriever

    def _post(self, messages: list[dict[str, str]]) -> str:
        """Send one chat request (retries and backoff in the shared client); return the text."""
        try:
            return self._client.chat(messages, temperature=0)
        except RemoteBackendError as error:
            raise RemoteTranslationError(str(error)) from error

    def _translate_valid(self, command: str, examples: Sequence[Example]) -> Translation:
        messages = build_messages(command, examples)
        answer = self._post(messages)
        try:
            return Translation(parse_answer(answer, command), confidence=1.0)
        except RemoteTranslationError as first_error:
            messages = [
                *messages,
                {"role": "assistant", "content": answer},
                {"role": "user", "content": f"That answer is invalid: {first_error}. Reply with "
                 "one corrected formula only."},
            ]
            second = self._post(messages)
            try:
                return Translation(parse_answer(second, command), confidence=1.0)
            except RemoteTranslationError as error:
                raise RemoteTranslationError(self._client.redact(
                    f"the remote model ({self.model!r}) gave no valid formula for {command!r} in "
                    f"two tries: {error}; rephrase the command or use the embedded backend"
                )) from error

    def translate(self, lifted_command: str) -> Translation:
        """Translate one lifted command; raise TranslationError / RemoteTranslationError."""
        check_lifted_command(lifted_command)
        (neighbours,) = self.retriever.nearest([lifted_command], self.k)
        return self._translate_valid(lifted_command, [e for e, _ in reversed(neighbours)])

    def translate_batch(
        self, lifted_commands: Sequence[str]
    ) -> list[Translation | TranslationError]:
        """Translate many, one request each; failures are returned in place."""
        results: list[Translation | TranslationError] = []
        for command in lifted_commands:
            try:
                results.append(self.translate(command))
            except TranslationError as error:
                results.append(error)
        return results

    def options(self) -> dict[str, Any]:
        """Return the endpoint settings (no key), for logs."""
        return {"base_url": self.base_url, "model": self.model, "api_key_env": self.api_key_env,
                "timeout_s": self.timeout_s, "max_retries": self.max_retries, "k": self.k}
