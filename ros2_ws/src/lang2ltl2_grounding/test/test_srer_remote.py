"""Remote SRER (core/srer/remote.py) over HTTP, against the fake OpenAI-compatible server.

The model's JSON gives the predicates (the rule parser is not involved); an invalid answer is
sent back once with its reason; the server's failures (down, slow, 429/5xx, malformed) end in
a clear RemoteBackendError in bounded time.
"""

from __future__ import annotations

import json
import logging
import time
from collections.abc import Iterator
from typing import Any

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
from lang2ltl2_grounding.core.errors import RemoteBackendError, UnsupportedCommandError
from lang2ltl2_grounding.core.remote_http import OpenAICompatibleClient, RemoteOptions
from lang2ltl2_grounding.core.srer import make_recognizer
from lang2ltl2_grounding.core.srer.remote import (
    InvalidAnswerError,
    RemoteSpatialReferenceRecognizer,
    predicates_from_answer,
)
from lang2ltl2_grounding.core.types import SpatialPredicate

COMMAND = ("go to the red car on the left-hand side of the bakery, then the bench between the "
           "cafe and Citibank, and always avoid Panera Bread")


def _expression(expression: str, relation: str = "", figure: str | None = None,
                grounds: tuple[str, ...] = ()) -> dict[str, Any]:
    return {"expression": expression, "relation": relation,
            "figure": expression if figure is None else figure, "grounds": list(grounds)}


GOOD = {
    "referring_expressions": [
        _expression("the red car on the left-hand side of the bakery",
                    "on the left-hand side of", "the red car", ("the bakery",)),
        _expression("the bench between the cafe and Citibank", "between", "bench",
                    ("cafe", "Citibank")),
        _expression("Panera Bread"),
    ],
    "lifted_command": "go to a, then b, and always avoid c",
}


@pytest.fixture()
def server() -> Iterator[FakeOpenAIServer]:
    with FakeOpenAIServer() as running:
        yield running


def _recognizer(base_url: str, sleeps: list[float] | None = None,
                **options: Any) -> RemoteSpatialReferenceRecognizer:
    settings = {"timeout_s": 5.0, "max_retries": 2, "backoff_s": 0.01,
                "api_key_env": "SRER_TEST_KEY", **options}
    recorded = sleeps if sleeps is not None else []
    client = OpenAICompatibleClient(
        RemoteOptions(base_url, "fake-chat", **settings), sleep=recorded.append)
    recognizer = make_recognizer("remote", client=client)
    assert isinstance(recognizer, RemoteSpatialReferenceRecognizer)
    return recognizer


def test_the_models_predicates_and_lifted_command(server, monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setenv("SRER_TEST_KEY", "local-key")
    server.script(CHAT, chat_reply("```json\n" + json.dumps(GOOD) + "\n```"))
    lifted = _recognizer(server.base_url).recognize(COMMAND)
    assert lifted.lifted_command == "go to a, then b, and always avoid c"
    assert lifted.predicates == (
        SpatialPredicate("a", "the red car on the left-hand side of the bakery", "left of",
                         "red car", ("bakery",)),
        SpatialPredicate("b", "the bench between the cafe and Citibank", "between", "bench",
                         ("cafe", "Citibank")),
        SpatialPredicate("c", "Panera Bread", "", "Panera Bread", ()),
    )
    (request,) = server.requests
    assert request.route == CHAT and request.headers["authorization"] == "Bearer local-key"
    assert request.body["model"] == "fake-chat" and request.body["temperature"] == 0
    assert request.messages[0]["role"] == "system"
    assert '"lifted_command"' in request.messages[0]["content"]  # the schema is in the prompt
    assert request.last_user_text == COMMAND


def test_predicates_come_from_the_model_not_a_rule_parser(server) -> None:  # noqa: ANN001
    # "by" is a relation phrasing of its own; the model calls it "near": its word stands.
    command = "visit the car by the bank"
    answer = {"referring_expressions": [_expression("the car by the bank", "near", "car",
                                                    ("bank",))],
              "lifted_command": "visit a"}
    server.script(CHAT, chat_reply(json.dumps(answer)))
    (predicate,) = _recognizer(server.base_url).recognize(command).predicates
    assert (predicate.relation, predicate.figure, predicate.grounds) == ("near", "car",
                                                                          ("bank",))


def test_symbols_follow_first_appearance_and_repeats_share_one(server) -> None:  # noqa: ANN001
    command = "go to the bank only after the park, and visit the bank at most twice"
    answer = {"referring_expressions": [_expression("the park"), _expression("the bank"),
                                        _expression("the bank")],
              "lifted_command": "go to b only after a, and visit b at most twice"}
    server.script(CHAT, chat_reply(json.dumps(answer)))
    lifted = _recognizer(server.base_url).recognize(command)
    assert lifted.lifted_command == "go to a only after b, and visit a at most twice"
    assert [(p.symbol, p.expression) for p in lifted.predicates] == [("a", "the bank"),
                                                                       ("b", "the park")]


def test_a_place_without_figure_is_kept(server) -> None:  # noqa: ANN001
    answer = {"referring_expressions": [_expression("the east of the station", "east of", "",
                                                    ("the station",))],
              "lifted_command": "go to a"}
    server.script(CHAT, chat_reply(json.dumps(answer)))
    (predicate,) = _recognizer(server.base_url).recognize("go to the east of the station"
                                                          ).predicates
    assert (predicate.relation, predicate.figure, predicate.grounds) == ("east of", "",
                                                                          ("station",))


@pytest.mark.parametrize(("answer", "reason"), [
    ("Sure! The expressions are Panera Bread.", "no JSON object"),
    ('{"referring_expressions": [}', "not valid JSON"),
    ({"referring_expressions": []}, "lifted_command: Field required"),
    ({**GOOD, "confidence": 0.9}, "confidence: Extra inputs"),
    ({"referring_expressions": [{**_expression("Panera Bread"), "grounds": "none"}],
      "lifted_command": "go to a"}, "grounds: Input should be a valid list"),
    ({"referring_expressions": [_expression("the moon")], "lifted_command": "go to a"},
     "'the moon' is not in the command"),
    ({"referring_expressions": [_expression("the bench between the cafe and Citibank",
                                            "between", "bench", ("cafe",))],
      "lifted_command": "go to a"}, "takes 2 ground"),
    ({"referring_expressions": [_expression("Panera Bread", "", None, ("bakery",))],
      "lifted_command": "go to a"}, "but no relation"),
    ({"referring_expressions": [_expression("the red car on the left-hand side of the bakery",
                                            "left of", "truck", ("bakery",))],
      "lifted_command": "go to a"}, "'truck' is not a part"),
    ({**GOOD, "lifted_command": "go to a, then b, and always avoid Panera Bread"},
     "leaves out c"),
    ({**GOOD, "lifted_command": "go to a, then b, and always avoid c or d"}, "uses d"),
    ({**GOOD, "lifted_command": "go to a, then b, and never avoid c"}, "not the command"),
])
def test_invalid_answers_name_the_problem(answer: object, reason: str) -> None:
    text = answer if isinstance(answer, str) else json.dumps(answer)
    with pytest.raises(InvalidAnswerError, match=reason):
        predicates_from_answer(text, COMMAND)


def test_invalid_then_valid_is_retried_once_with_the_reason(server) -> None:  # noqa: ANN001
    bad = {**GOOD, "lifted_command": "go to a, then b"}
    server.script(CHAT, chat_reply(json.dumps(bad)), chat_reply(json.dumps(GOOD)))
    lifted = _recognizer(server.base_url).recognize(COMMAND)
    assert lifted.lifted_command == GOOD["lifted_command"]
    first, second = server.requests
    assert second.messages[:-2] == first.messages
    assert second.messages[-2] == {"role": "assistant", "content": json.dumps(bad)}
    assert "invalid" in second.last_user_text and "leaves out c" in second.last_user_text


def test_invalid_twice_is_a_clear_error(server) -> None:  # noqa: ANN001
    server.script(CHAT, chat_reply("no idea"), chat_reply('{"expressions": ["Panera Bread"]}'))
    with pytest.raises(RemoteBackendError, match="no valid answer .* in two tries: the JSON"):
        _recognizer(server.base_url).recognize(COMMAND)
    assert len(server.requests) == 2


def test_too_many_or_no_expressions_are_refused_without_retry(server) -> None:  # noqa: ANN001
    command = "visit a1, b1, c1, d1, e1 and f1"
    many = {"referring_expressions": [_expression(name) for name in command[6:].replace(
        " and", ",").split(", ")], "lifted_command": "visit a, b, c, d, h and x"}
    none = {"referring_expressions": [], "lifted_command": "go home"}
    server.script(CHAT, chat_reply(json.dumps(many)), chat_reply(json.dumps(none)))
    recognizer = _recognizer(server.base_url)
    with pytest.raises(UnsupportedCommandError, match="more than 5 places"):
        recognizer.recognize(command)
    with pytest.raises(UnsupportedCommandError, match="no landmark or object"):
        recognizer.recognize("go home")
    assert len(server.requests) == 2


def test_rate_limit_and_server_errors_are_retried(server) -> None:  # noqa: ANN001
    server.script(CHAT, error_reply(429, "slow down", retry_after=2), error_reply(503),
                  chat_reply(json.dumps(GOOD)))
    sleeps: list[float] = []
    lifted = _recognizer(server.base_url, sleeps).recognize(COMMAND)
    assert len(lifted.predicates) == 3 and len(server.requests) == 3
    assert sleeps == [2.0, 0.02]  # Retry-After honoured, then the exponential backoff


def test_server_errors_exhaust_the_retries(server) -> None:  # noqa: ANN001
    server.respond_with(CHAT, error_reply(500, "overloaded"))
    with pytest.raises(RemoteBackendError, match=r"after 3 attempt\(s\) \(HTTP 500: overloaded"):
        _recognizer(server.base_url).recognize(COMMAND)
    assert len(server.requests) == 3


def test_a_slow_server_times_out_in_bounded_time(server) -> None:  # noqa: ANN001
    server.respond_with(CHAT, slow(chat_reply(json.dumps(GOOD)), 5.0))
    started = time.monotonic()
    with pytest.raises(RemoteBackendError, match=r"no answer within timeout_s = 0.3 s"):
        _recognizer(server.base_url, timeout_s=0.3, max_retries=1).recognize(COMMAND)
    assert time.monotonic() - started < 2.0  # two attempts of 0.3 s, not the server's 5 s
    assert len(server.requests) == 2


def test_a_server_that_is_down(monkeypatch) -> None:  # noqa: ANN001
    started = time.monotonic()
    with pytest.raises(RemoteBackendError, match="could not reach .* check that it is running"):
        _recognizer(closed_port_url(), max_retries=1).recognize(COMMAND)
    assert time.monotonic() - started < 2.0


@pytest.mark.parametrize(("reply", "reason"), [
    (raw_reply(b"<html>Bad Gateway</html>", content_type="text/html"), "not JSON"),
    (raw_reply(b'{"choices": []}'), "no choices"),
    (raw_reply(b'{"choices": [{"message": {"content": null}}]}'), "non-text content"),
    (error_reply(404, "model 'fake-chat' not found"), "rejected the request .* not found"),
])
def test_malformed_or_refused_answers(server, reply, reason) -> None:  # noqa: ANN001
    server.script(CHAT, reply)
    with pytest.raises(RemoteBackendError, match=reason):
        _recognizer(server.base_url).recognize(COMMAND)
    assert len(server.requests) == 1 and not server.unscripted


def test_the_key_never_appears_in_errors_or_logs(server, monkeypatch, caplog) -> None:  # noqa: ANN001
    secret = "sk-srer-test-feedc0de"
    monkeypatch.setenv("SRER_TEST_KEY", secret)
    echo = json.dumps({"referring_expressions": [_expression(f"the {secret}")],
                       "lifted_command": "go to a"})
    many = json.dumps({"referring_expressions": [_expression(name) for name in (
        "the red car", "the bench", "the cafe", "Citibank", "Panera Bread", secret)],
                       "lifted_command": "go to a"})
    server.script(CHAT, error_reply(401, f"bad key {secret}"), chat_reply(echo),
                  chat_reply(echo), chat_reply(many))
    caplog.set_level(logging.DEBUG)
    messages = []
    for _ in range(3):
        with pytest.raises((RemoteBackendError, UnsupportedCommandError)) as raised:
            _recognizer(server.base_url).recognize(COMMAND)
        messages.append(str(raised.value))
    assert all(secret not in message for message in messages), messages
    assert all("[redacted]" in message for message in messages), messages
    assert all(secret not in record.getMessage() for record in caplog.records)
