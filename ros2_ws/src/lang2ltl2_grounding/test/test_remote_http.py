"""The OpenAI-compatible client (core/remote_http.py) and REG's remote embeddings over HTTP.

Against the fake server of ``fake_openai_server.py`` on 127.0.0.1: the right answer (REG ranks
a map with a remote embedding model), a slow server, a server that is down, malformed answers,
429/5xx with retry, vision requests in the wire format, and the API key's value kept out of
every error message and log record.
"""

from __future__ import annotations

import base64
import logging
import math
import time
import zlib
from collections.abc import Iterator, Sequence

import numpy as np
import pytest
from fake_openai_server import (
    CHAT,
    EMBEDDINGS,
    FakeOpenAIServer,
    RecordedRequest,
    Reply,
    chat_reply,
    closed_port_url,
    decode_data_url,
    embeddings_reply,
    error_reply,
    raw_reply,
    slow,
)
from lang2ltl2_grounding.core.embeddings import RemoteEmbedder, make_embedder
from lang2ltl2_grounding.core.errors import RemoteBackendError
from lang2ltl2_grounding.core.reg import LandmarkRanker
from lang2ltl2_grounding.core.remote_http import (
    MAX_RETRY_AFTER_S,
    OpenAICompatibleClient,
    RemoteOptions,
)
from semantic_map.core.model import Landmark

KEY_ENV = "REMOTE_HTTP_TEST_KEY"
DIMENSION = 64


@pytest.fixture()
def server() -> Iterator[FakeOpenAIServer]:
    with FakeOpenAIServer() as running:
        yield running


def _hashed_words(text: str) -> list[float]:
    """A bag-of-words vector: each word adds 1 to a hashed dimension (a stand-in model)."""
    vector = [0.0] * DIMENSION
    for word in text.lower().replace(";", " ").replace(":", " ").split():
        vector[zlib.crc32(word.encode()) % DIMENSION] += 1.0
    return vector


def _embed_inputs(request: RecordedRequest) -> Reply:
    return embeddings_reply([_hashed_words(text) for text in request.inputs])


def _client(base_url: str, sleeps: list[float] | None = None, **options: float) -> (
        OpenAICompatibleClient):
    settings = {"timeout_s": 5.0, "max_retries": 2, "backoff_s": 0.01, **options}
    recorded = sleeps if sleeps is not None else []
    return OpenAICompatibleClient(
        RemoteOptions(base_url, "fake-embed", KEY_ENV, **settings), sleep=recorded.append)


def _embedder(base_url: str, **options: float) -> RemoteEmbedder:
    return RemoteEmbedder("unused", "unused", client=_client(base_url, **options))


LANDMARKS = [
    Landmark("jiaho_supermarket", "Jiaho supermarket", {"shop": "supermarket"}, 0, 0, "w0"),
    Landmark("panera_bread", "Panera Bread", {"amenity": "fast_food"}, 10, 0, "w1"),
    Landmark("citibank", "Citibank", {"amenity": "bank"}, 20, 0, "w2"),
]


def test_reg_ranks_a_map_with_remote_embeddings(server, monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setenv(KEY_ENV, "emb-key")
    server.respond_with(EMBEDDINGS, _embed_inputs)
    ranker = LandmarkRanker(LANDMARKS, _embedder(server.base_url), min_similarity=0.1)
    top = ranker.rank("the supermarket", top_k=3)
    assert top[0].landmark_id == "jiaho_supermarket"
    assert ranker.rank("the bank")[0].landmark_id == "citibank"
    requests = server.requests_to(EMBEDDINGS)
    assert requests[0].body["model"] == "fake-embed"
    assert requests[0].headers["authorization"] == "Bearer emb-key"
    assert any("Citibank" in text for text in requests[0].inputs)  # the landmark texts
    assert requests[-1].inputs == ["the bank"]


def test_embeddings_are_unit_vectors_in_input_order(server) -> None:  # noqa: ANN001
    rows = {"data": [{"index": 1, "embedding": [0.0, 2.0]}, {"index": 0, "embedding": [3.0, 4.0]}]}
    server.script(EMBEDDINGS, Reply(body=rows))
    vectors = _embedder(server.base_url).embed(["x", "y"])
    assert np.allclose(vectors, [[0.6, 0.8], [0.0, 1.0]])


def test_rate_limit_then_server_errors_are_retried(server) -> None:  # noqa: ANN001
    sleeps: list[float] = []
    server.script(EMBEDDINGS, error_reply(429, retry_after=1000), error_reply(502),
                  embeddings_reply([[1.0, 0.0]]))
    client = _client(server.base_url, sleeps, max_retries=3)
    assert client.embeddings(["x"]) == [[1.0, 0.0]]
    assert sleeps == [MAX_RETRY_AFTER_S, 0.02]  # a huge Retry-After is capped
    assert len(server.requests) == 3


@pytest.mark.parametrize("status", [400, 401, 404, 422])
def test_client_errors_are_not_retried(server, status: int) -> None:  # noqa: ANN001
    server.respond_with(EMBEDDINGS, error_reply(status, "nope"))
    with pytest.raises(RemoteBackendError, match=f"HTTP {status}: nope"):
        _client(server.base_url).embeddings(["x"])
    assert len(server.requests) == 1


def test_a_slow_embedding_server_times_out_in_bounded_time(server) -> None:  # noqa: ANN001
    server.respond_with(EMBEDDINGS, slow(embeddings_reply([[1.0]]), 5.0))
    started = time.monotonic()
    with pytest.raises(RemoteBackendError, match=r"after 3 attempt\(s\) \(no answer within"):
        _embedder(server.base_url, timeout_s=0.2).embed(["x"])
    assert time.monotonic() - started < 2.0
    assert len(server.requests) == 3


def test_an_embedding_server_that_is_down() -> None:
    started = time.monotonic()
    with pytest.raises(RemoteBackendError, match="could not reach .* or use the embedded"):
        make_embedder("remote", base_url=closed_port_url(), model="m", max_retries=1,
                      backoff_s=0.01).embed(["x"])
    assert time.monotonic() - started < 2.0


@pytest.mark.parametrize(("reply", "reason"), [
    (raw_reply(b"Internal error", content_type="text/plain"), "not JSON"),
    (raw_reply(b"[1, 2]"), "JSON that is not an object"),
    (Reply(body={"object": "list"}), "no data"),
    (Reply(body={"data": [{"embedding": "0.1 0.2"}]}), "no data"),
    (embeddings_reply([[1.0, 0.0]]), "1 vectors for 2 texts"),
    (embeddings_reply([[1.0, 0.0], [1.0]]), "different lengths"),
    (raw_reply(b'{"data": [{"index": 0, "embedding": [NaN, 1.0]}, '
               b'{"index": 1, "embedding": [1.0, 1.0]}]}'), "not finite"),
])
def test_malformed_embeddings_are_clear_errors(server, reply, reason) -> None:  # noqa: ANN001
    server.script(EMBEDDINGS, reply)
    with pytest.raises(RemoteBackendError, match=reason):
        _embedder(server.base_url).embed(["x", "y"])
    assert len(server.requests) == 1


def test_vision_requests_carry_their_image(server) -> None:  # noqa: ANN001
    # The wire format of a vision chat request: a user message with text and image_url parts.
    png = b"\x89PNG\r\n\x1a\nfake pixels"
    server.script(CHAT, chat_reply("a red car in front of a bakery"))
    answer = _client(server.base_url).chat_with_image("What is in this image?", png)
    assert answer == "a red car in front of a bakery"
    (request,) = server.requests
    assert request.last_user_text == "What is in this image?"
    assert [decode_data_url(found) for found in request.image_urls] == [("image/png", png)]
    assert base64.b64encode(png).decode() in request.image_urls[0]


def test_unscripted_requests_fail_at_once(server) -> None:  # noqa: ANN001
    with pytest.raises(RemoteBackendError, match="HTTP 501: fake server: no reply scripted"):
        _client(server.base_url).chat([{"role": "user", "content": "hi"}])
    assert len(server.unscripted) == 1


def test_the_key_never_appears_in_errors_or_logs(server, monkeypatch, caplog) -> None:  # noqa: ANN001
    secret = "sk-emb-test-0123456789abcdef"
    monkeypatch.setenv(KEY_ENV, secret)

    def echo(request: RecordedRequest) -> Reply:
        return error_reply(401, f"Incorrect API key provided: {request.headers['authorization']}")

    caplog.set_level(logging.DEBUG)
    failures = [echo, error_reply(503, f"upstream rejected {secret}"),
                raw_reply(f"<p>key={secret}</p>".encode(), content_type="text/html"),
                raw_reply(b'{"data": "' + secret.encode() + b'"}')]
    messages = []
    for failure in failures:
        server.respond_with(EMBEDDINGS, failure)
        with pytest.raises(RemoteBackendError) as raised:
            _embedder(server.base_url, max_retries=1).embed(["x"])
        messages.append(str(raised.value))
    assert server.requests[0].headers["authorization"] == f"Bearer {secret}"  # it was sent
    assert all(secret not in message for message in messages), messages
    assert KEY_ENV in messages[0]  # the 401 names the variable to fix, never its value
    assert "[redacted]" in messages[0] and "[redacted]" in messages[2]
    assert all(secret not in record.getMessage() for record in caplog.records)


def _cosine(first: Sequence[float], second: Sequence[float]) -> float:
    dot = sum(a * b for a, b in zip(first, second, strict=True))
    return dot / math.sqrt(sum(a * a for a in first) * sum(b * b for b in second))


def test_the_stand_in_model_separates_words() -> None:
    # The ranking test above means something only if the stand-in tells texts apart.
    assert _cosine(_hashed_words("the bank"), _hashed_words("Citibank amenity bank")) > 0.3
    assert _cosine(_hashed_words("supermarket"), _hashed_words("Citibank amenity bank")) < 0.3
