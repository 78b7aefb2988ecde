"""A small client for OpenAI-compatible HTTP APIs (chat completions, with images, and embeddings).

Every remote backend of the grounding core (SRER, LT, REG) talks to its server through
:class:`OpenAICompatibleClient`: OpenAI itself, vLLM, Ollama (``/v1``), llama.cpp's server, or
anything else that speaks ``POST {base_url}/chat/completions`` and ``POST
{base_url}/embeddings``. The key comes from an environment variable named by the caller (never
from a parameter file). Timeouts, retries with exponential backoff on connection errors, 429
and 5xx answers (a ``Retry-After`` of a 429 or 503 is honoured, up to
:data:`MAX_RETRY_AFTER_S`), and one exception type, :class:`~lang2ltl2_grounding.core.errors.
RemoteBackendError`, whose message names the server, what went wrong, and what to check.
The key's value never appears in a message: text that comes from the server (an error body,
a malformed answer) is passed through :meth:`OpenAICompatibleClient.redact` first, and the
backends built on the client redact the model answers they quote the same way.

Only the standard library is used, so importing this module costs nothing.
"""

from __future__ import annotations

import json
import os
import time
import urllib.error
import urllib.request
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from lang2ltl2_grounding.core.errors import RemoteBackendError

__all__ = [
    "DEFAULT_API_KEY_ENV",
    "MAX_RETRY_AFTER_S",
    "REDACTED",
    "OpenAICompatibleClient",
    "RemoteOptions",
]

#: Environment variable read for the API key when the caller names none.
DEFAULT_API_KEY_ENV = "OPENAI_API_KEY"

#: HTTP statuses worth retrying: rate limits and transient server errors.
_RETRYABLE_STATUSES = frozenset({408, 409, 429, 500, 502, 503, 504})

#: The longest server-requested wait (``Retry-After``) honoured before a retry, in seconds.
MAX_RETRY_AFTER_S = 30.0

#: What replaces the API key's value wherever server text is quoted in a message.
REDACTED = "[redacted]"


@dataclass(frozen=True)
class RemoteOptions:
    """Where and how to reach an OpenAI-compatible server.

    ``base_url`` includes the API version prefix, e.g. ``https://api.openai.com/v1`` or
    ``http://127.0.0.1:8000/v1``. ``api_key_env`` names the environment variable holding the
    key; an unset or empty variable sends no Authorization header (local servers need none).
    """

    base_url: str
    model: str
    api_key_env: str = DEFAULT_API_KEY_ENV
    timeout_s: float = 30.0
    max_retries: int = 3
    backoff_s: float = 1.0


class OpenAICompatibleClient:
    """JSON-over-HTTP client for ``/chat/completions`` and ``/embeddings``.

    Args:
        options: server, model, key variable, timeout and retry policy.
        opener: a replacement for ``urllib.request.urlopen`` (tests inject a fake one).
        sleep: a replacement for ``time.sleep`` (tests avoid waiting for backoff).

    """

    def __init__(
        self,
        options: RemoteOptions,
        opener: Callable[..., Any] | None = None,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        if not options.base_url.startswith(("http://", "https://")):
            raise RemoteBackendError(
                f"remote base_url {options.base_url!r} is not an http(s) URL; set it to the "
                "server's API root, e.g. 'http://127.0.0.1:8000/v1'"
            )
        if not options.model:
            raise RemoteBackendError(
                f"no model name given for the remote server {options.base_url}; set the "
                "'model' option to a model the server serves"
            )
        self.options = options
        self._open = opener or urllib.request.urlopen
        self._sleep = sleep

    def redact(self, text: str) -> str:
        """Return ``text`` with the API key's value (if one is set) replaced by [redacted].

        For any text a message quotes from the server or the model: a server may echo the
        key it was sent (some echo it in their 401 answers).
        """
        key = os.environ.get(self.options.api_key_env, "")
        return text.replace(key, REDACTED) if key else text

    def post_json(self, path: str, payload: dict[str, Any]) -> dict[str, Any]:
        """POST ``payload`` to ``{base_url}/{path}`` and return the decoded JSON answer.

        Retries connection failures, timeouts and retryable statuses up to ``max_retries``
        times with exponential backoff; raises RemoteBackendError with the last reason.
        """
        url = self.options.base_url.rstrip("/") + "/" + path.lstrip("/")
        headers = {"Content-Type": "application/json", "Accept": "application/json"}
        key = os.environ.get(self.options.api_key_env, "")
        if key:
            headers["Authorization"] = f"Bearer {key}"
        body = json.dumps(payload).encode("utf-8")
        attempts = max(1, self.options.max_retries + 1)
        reason = "no attempt made"
        retry_after = 0.0
        for attempt in range(attempts):
            if attempt:
                backoff = self.options.backoff_s * (2 ** (attempt - 1))
                self._sleep(max(backoff, retry_after))
                retry_after = 0.0
            request = urllib.request.Request(url, data=body, headers=headers, method="POST")
            try:
                with self._open(request, timeout=self.options.timeout_s) as response:
                    raw = response.read()
            except urllib.error.HTTPError as error:
                detail = self.redact(_error_detail(error))
                reason = f"HTTP {error.code}{': ' + detail if detail else ''}"
                retry_after = _retry_after_s(error)
                if error.code in (401, 403):
                    raise RemoteBackendError(
                        f"the remote server {url} refused the request ({reason}); put a valid "
                        f"key in the environment variable {self.options.api_key_env}"
                    ) from error
                if error.code not in _RETRYABLE_STATUSES:
                    raise RemoteBackendError(
                        f"the remote server {url} rejected the request ({reason}); check the "
                        f"model name {self.options.model!r} and the server's API"
                    ) from error
                continue
            except (urllib.error.URLError, TimeoutError, OSError) as error:
                cause = getattr(error, "reason", error)
                if isinstance(cause, TimeoutError):
                    reason = f"no answer within timeout_s = {self.options.timeout_s:g} s"
                else:
                    reason = self.redact(str(cause) or type(error).__name__)
                continue
            try:
                answer = json.loads(raw.decode("utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError) as error:
                raise RemoteBackendError(
                    f"the remote server {url} answered with something that is not JSON "
                    f"({self.redact(repr(raw[:80]))}); check that base_url points at an "
                    "OpenAI-compatible API"
                ) from error
            if not isinstance(answer, dict):
                raise RemoteBackendError(
                    f"the remote server {url} answered with JSON that is not an object; check "
                    "that base_url points at an OpenAI-compatible API"
                )
            return answer
        raise RemoteBackendError(
            f"could not reach the remote server {url} after {attempts} attempt(s) ({reason}); "
            f"check that it is running and that base_url is right, or use the embedded backend"
        )

    def chat(self, messages: Sequence[dict[str, Any]], **parameters: Any) -> str:
        """Return the text of the first choice of a chat completion.

        ``parameters`` go into the request as they are (``temperature``, ``max_tokens``,
        ``response_format``...).
        """
        payload: dict[str, Any] = {"model": self.options.model, "messages": list(messages)}
        payload.update(parameters)
        answer = self.post_json("chat/completions", payload)
        try:
            content = answer["choices"][0]["message"]["content"]
        except (KeyError, IndexError, TypeError) as error:
            raise RemoteBackendError(
                f"the chat answer of {self.options.base_url} has no choices[0].message.content; "
                "check that the server speaks the OpenAI chat completions API"
            ) from error
        if not isinstance(content, str):
            raise RemoteBackendError(
                f"the chat answer of {self.options.base_url} has non-text content; use a text "
                "model"
            )
        return content

    def chat_with_image(self, question: str, image: bytes, mime_type: str = "image/png",
                        **parameters: Any) -> str:
        """Return a vision model's answer to ``question`` about one encoded image.

        The image goes as an ``image_url`` content part holding a ``data:`` URI (base64), the
        OpenAI vision message format that vLLM, Ollama and llama.cpp's server also accept.
        """
        import base64

        uri = f"data:{mime_type};base64,{base64.b64encode(image).decode('ascii')}"
        content = [{"type": "text", "text": question},
                   {"type": "image_url", "image_url": {"url": uri}}]
        return self.chat([{"role": "user", "content": content}], **parameters)

    def embeddings(self, texts: Sequence[str]) -> list[list[float]]:
        """Return one embedding vector per text, in the order of ``texts``."""
        if not texts:
            return []
        answer = self.post_json("embeddings", {"model": self.options.model, "input": list(texts)})
        try:
            rows = sorted(answer["data"], key=lambda row: row.get("index", 0))
            vectors = [[float(value) for value in row["embedding"]] for row in rows]
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise RemoteBackendError(
                f"the embeddings answer of {self.options.base_url} has no data[].embedding "
                "lists; check that the server speaks the OpenAI embeddings API"
            ) from error
        if len(vectors) != len(texts) or len({len(vector) for vector in vectors}) > 1:
            raise RemoteBackendError(
                f"the embeddings answer of {self.options.base_url} has {len(vectors)} vectors "
                f"for {len(texts)} texts (or vectors of different lengths); check the server"
            )
        return vectors


def _retry_after_s(error: urllib.error.HTTPError) -> float:
    """Return the seconds a 429/503 answer's ``Retry-After`` asks for (capped), else 0."""
    value = error.headers.get("Retry-After", "") if error.headers else ""
    try:
        seconds = float(value)
    except ValueError:
        return 0.0  # absent, or an HTTP date: the exponential backoff decides
    return min(max(seconds, 0.0), MAX_RETRY_AFTER_S)


def _error_detail(error: urllib.error.HTTPError) -> str:
    """Return the server's error message from an HTTP error body, if it has one."""
    try:
        raw = error.read().decode("utf-8", "replace")
    except Exception:  # noqa: BLE001 - the body is only a hint for the message
        return ""
    try:
        decoded = json.loads(raw)
        message = decoded.get("error", {})
        if isinstance(message, dict):
            message = message.get("message", "")
        return str(message)[:200]
    except (json.JSONDecodeError, AttributeError):
        return raw[:200]
