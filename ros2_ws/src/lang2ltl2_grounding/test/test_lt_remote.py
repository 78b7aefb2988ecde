"""Remote LT backend over HTTP, against the fake OpenAI-compatible server (fake_openai_server)."""

from __future__ import annotations

import logging
import time
from collections.abc import Iterator, Sequence

import pytest
from fake_openai_server import (
    CHAT,
    FakeOpenAIServer,
    chat_reply,
    closed_port_url,
    error_reply,
    raw_reply,
    slow,
)
from lang2ltl2_grounding.core.errors import RemoteBackendError, TranslationError
from lang2ltl2_grounding.core.lt.lifted_dataset import Example
from lang2ltl2_grounding.core.lt.remote import (
    RemoteTranslationError,
    RemoteTranslator,
    parse_answer,
)
from lang2ltl2_grounding.core.lt.translator import make_translator
from lang2ltl2_ltl.spot_adapter import are_equivalent

EXAMPLES = [
    Example("go to a and then b", ("F", "&", "a", "F", "b"), "F(a & Fb)", "sequenced_visit", 2),
    Example("always avoid a", ("G", "!", "a"), "G!a", "global_avoidance", 1),
    Example("visit a", ("F", "a"), "Fa", "visit", 1),
]


class WordOverlapRetriever:
    """A cheap stand-in for the embedding retriever: most shared words first."""

    def nearest(self, commands: Sequence[str], k: int = 1) -> list[list[tuple[Example, float]]]:
        out = []
        for command in commands:
            words = set(command.split())
            scored = sorted(EXAMPLES, key=lambda e: -len(words & set(e.utterance.split())))
            out.append([(e, 1.0) for e in scored[:k]])
        return out


@pytest.fixture()
def server() -> Iterator[FakeOpenAIServer]:
    with FakeOpenAIServer() as running:
        yield running


def _translator(base_url: str, **options: object) -> RemoteTranslator:
    defaults = {"base_url": base_url, "model": "fake-model", "api_key_env": "LT_TEST_KEY",
                "timeout_s": 5.0, "max_retries": 2, "retriever": WordOverlapRetriever(), "k": 2,
                "sleep": lambda _: None}
    defaults.update(options)
    return make_translator("remote", **defaults)


def test_success_sends_examples_and_key(server, monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setenv("LT_TEST_KEY", "secret")
    server.script(CHAT, chat_reply("LTL: F(a & F b) & G !c"))
    result = _translator(server.base_url).translate("go to a and then b, and always avoid c")
    assert are_equivalent(result.lifted_ltl, "F(a & Fb) & G!c")
    (request,) = server.requests
    assert request.path == "/v1/chat/completions"
    assert request.headers["authorization"] == "Bearer secret"
    assert request.body["model"] == "fake-model"
    prompt = request.last_user_text
    assert "Command: go to a and then b\nLTL: F(a & Fb)" in prompt
    assert prompt.rstrip().endswith("Command: go to a and then b, and always avoid c\nLTL:")


def test_invalid_then_valid_answer_is_retried_once(server) -> None:  # noqa: ANN001
    server.script(CHAT, chat_reply("F(a & F z)"), chat_reply("```\nF(a & F b)\n```"))
    result = _translator(server.base_url).translate("go to a and then b")
    assert are_equivalent(result.lifted_ltl, "F(a & Fb)")
    assert len(server.requests) == 2
    follow_up = server.requests[1].messages
    assert follow_up[-2] == {"role": "assistant", "content": "F(a & F z)"}
    assert "z" in follow_up[-1]["content"] and "invalid" in follow_up[-1]["content"]


def test_invalid_twice_raises_a_clear_error(server) -> None:  # noqa: ANN001
    server.script(CHAT, chat_reply("I think it is (a U"), chat_reply("no idea"))
    with pytest.raises(RemoteTranslationError, match="no valid formula .* in two tries"):
        _translator(server.base_url).translate("go to a and then b")
    assert len(server.requests) == 2


def test_http_429_and_500_then_success(server) -> None:  # noqa: ANN001
    server.script(CHAT, error_reply(429, "rate limited"), error_reply(500), error_reply(503),
                  chat_reply("G !a"))
    result = _translator(server.base_url, max_retries=3).translate("always avoid a")
    assert are_equivalent(result.lifted_ltl, "G!a")
    assert len(server.requests) == 4


def test_http_errors_exhaust_retries(server) -> None:  # noqa: ANN001
    server.respond_with(CHAT, error_reply(500))
    with pytest.raises(RemoteBackendError, match="3 attempt"):
        _translator(server.base_url).translate("always avoid a")
    assert len(server.requests) == 3


def test_timeout_is_reported(server) -> None:  # noqa: ANN001
    server.respond_with(CHAT, slow(chat_reply("F a"), 5.0))
    translator = _translator(server.base_url, timeout_s=0.3, max_retries=1)
    started = time.monotonic()
    with pytest.raises(RemoteTranslationError, match=r"no answer within timeout_s = 0.3 s"):
        translator.translate("visit a")
    assert time.monotonic() - started < 2.0


def test_a_server_that_is_down() -> None:
    started = time.monotonic()
    with pytest.raises(RemoteTranslationError, match="could not reach .*Connection refused"):
        _translator(closed_port_url(), max_retries=1).translate("visit a")
    assert time.monotonic() - started < 2.0


def test_malformed_answer_is_a_clear_error(server) -> None:  # noqa: ANN001
    server.script(CHAT, raw_reply(b"<html>502 Bad Gateway</html>", content_type="text/html"))
    with pytest.raises(RemoteTranslationError, match="not JSON"):
        _translator(server.base_url).translate("visit a")
    assert len(server.requests) == 1


def test_the_key_never_appears_in_errors_or_logs(server, monkeypatch, caplog) -> None:  # noqa: ANN001
    secret = "sk-lt-test-5c0ffee5ecret"
    monkeypatch.setenv("LT_TEST_KEY", secret)
    echo = f"you sent Bearer {secret}"
    server.script(CHAT, error_reply(401, f"invalid key {secret}"))
    server.script(CHAT, chat_reply(echo), chat_reply(echo))
    server.script(CHAT, raw_reply(echo.encode()))
    server.respond_with(CHAT, error_reply(503, echo))
    caplog.set_level(logging.DEBUG)
    messages = []
    for _ in range(4):
        with pytest.raises(RemoteBackendError) as raised:
            _translator(server.base_url, max_retries=1).translate("visit a")
        messages.append(str(raised.value))
    assert server.requests[0].headers["authorization"] == f"Bearer {secret}"  # it was sent
    assert all(secret not in message for message in messages), messages
    assert "[redacted]" in messages[0] and "[redacted]" in messages[1]
    assert all(secret not in record.getMessage() for record in caplog.records)


def test_batch_returns_errors_in_place(server) -> None:  # noqa: ANN001
    server.script(CHAT, chat_reply("F a"))
    results = _translator(server.base_url).translate_batch(["", "visit a", "fly home"])
    assert isinstance(results[0], TranslationError)
    assert are_equivalent(results[1].lifted_ltl, "Fa")
    assert isinstance(results[2], TranslationError) and "no lifted symbol" in str(results[2])


def test_parse_answer_rejects_foreign_symbols() -> None:
    assert parse_answer("LTL: `G(a -> F b)`.", "whenever a go to b") == "G(a -> Fb)"
    with pytest.raises(RemoteTranslationError, match="does not mention"):
        parse_answer("F c", "visit a")
    assert parse_answer("F(x & F e)", "go to x, then e") == "F(x & Fe)"  # other place letters


def test_missing_base_url_is_a_clear_error() -> None:
    with pytest.raises(RemoteBackendError, match="base_url"):
        make_translator("remote", model="m", retriever=WordOverlapRetriever())
