"""The remote captioner over HTTP: a local OpenAI-compatible vision server on 127.0.0.1."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from fake_openai_server import (
    CHAT,
    FakeOpenAIServer,
    chat_reply,
    closed_port_url,
    decode_data_url,
    error_reply,
    raw_reply,
    slow,
)
from lang2ltl2_grounding.core.captioning import (
    CAPTION_QUESTION,
    MAX_CAPTION_CHARACTERS,
    RemoteCaptioner,
)
from lang2ltl2_grounding.core.errors import RemoteBackendError
from semantic_map.cli import main as map_main
from semantic_map.core.captioning import make_captioners
from semantic_map.core.cities import build_city
from semantic_map.core.model import Caption
from semantic_map.core.render_images import render_object
from semantic_map.core.storage import load_map


@pytest.fixture()
def server():  # noqa: ANN201
    with FakeOpenAIServer() as running:
        yield running


def _captioner(url: str, **options: object) -> RemoteCaptioner:
    return RemoteCaptioner(base_url=url, model="test-vlm", timeout_s=2.0, **options)


def test_the_image_and_the_question_go_over_the_wire(server) -> None:  # noqa: ANN001
    server.script(CHAT, chat_reply("A red bicycle parked on the sidewalk."))
    image = render_object("bicycle", "red")
    captions = _captioner(server.base_url).caption(image, "object")
    assert captions == [Caption("A red bicycle parked on the sidewalk.", "remote:test-vlm")]
    (request,) = server.requests
    assert request.last_user_text == CAPTION_QUESTION
    assert request.body["model"] == "test-vlm" and request.body["temperature"] == 0
    ((mime, data),) = [decode_data_url(url) for url in request.image_urls]
    assert mime == "image/png"
    sent = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    assert np.array_equal(sent, image)


def test_a_long_answer_is_cut_at_a_sentence(server) -> None:  # noqa: ANN001
    long = "A blue car with a white roof. " * 30
    server.script(CHAT, chat_reply(long))
    text = _captioner(server.base_url).describe(b"\x89PNG fake")
    assert len(text) <= MAX_CAPTION_CHARACTERS and text.endswith("roof.")


@pytest.mark.parametrize("answer", ["", "   ", "I'm sorry, I can't see images."])
def test_empty_or_refusing_answers_are_errors(server, answer: str) -> None:  # noqa: ANN001
    server.script(CHAT, chat_reply(answer))
    with pytest.raises(RemoteBackendError, match="gave no description"):
        _captioner(server.base_url).describe(b"png")


def test_malformed_output_is_a_clear_error(server) -> None:  # noqa: ANN001
    server.script(CHAT, raw_reply(b'{"choices": []}'))
    with pytest.raises(RemoteBackendError, match=r"no choices\[0\].message.content"):
        _captioner(server.base_url).describe(b"png")


def test_a_server_error_is_retried_then_answers(server) -> None:  # noqa: ANN001
    server.script(CHAT, error_reply(503), chat_reply("A green bench."))
    captioner = _captioner(server.base_url)
    captioner.client._sleep = lambda seconds: None  # no real backoff wait in the test
    assert captioner.describe(b"png") == "A green bench."
    assert len(server.requests) == 2


def test_a_slow_server_times_out(server) -> None:  # noqa: ANN001
    server.script(CHAT, slow(chat_reply("late"), 3.0))
    captioner = _captioner(server.base_url, max_retries=0)
    captioner.client.options = type(captioner.client.options)(
        **{**captioner.client.options.__dict__, "timeout_s": 0.5})
    with pytest.raises(RemoteBackendError, match="no answer within timeout_s = 0.5 s"):
        captioner.describe(b"png")


def test_a_server_that_is_down() -> None:
    captioner = _captioner(closed_port_url(), max_retries=0)
    with pytest.raises(RemoteBackendError, match="could not reach the remote server"):
        captioner.describe(b"png")


def test_the_key_never_appears(server, monkeypatch) -> None:  # noqa: ANN001
    monkeypatch.setenv("H2_CAPTION_KEY", "sk-secret-value-123")
    server.script(CHAT, chat_reply("A sign reading sk-secret-value-123."))
    captioner = _captioner(server.base_url, api_key_env="H2_CAPTION_KEY")
    text = captioner.describe(b"png")
    assert "sk-secret-value-123" not in text and "[redacted]" in text
    assert server.requests[0].headers["authorization"] == "Bearer sk-secret-value-123"


def test_map_caption_command_through_the_entry_point(server, tmp_path, capsys) -> None:  # noqa: ANN001
    folder = tmp_path / "city1"
    build_city("city1", folder)
    server.respond_with(CHAT, chat_reply("A bicycle or a car, drawn."))
    (captioner,) = make_captioners(["remote"], base_url=server.base_url, model="test-vlm")
    assert isinstance(captioner, RemoteCaptioner)
    status = map_main(["caption", str(folder), "--captioners", "colour,remote",
                       "--base-url", server.base_url, "--model", "test-vlm"])
    assert status == 0, capsys.readouterr().err
    assert "remote:test-vlm 5" in capsys.readouterr().out
    remote_first = load_map(folder)
    sources = {c.source for c in remote_first.landmarks["blue_car"].captions}
    assert sources == {"opencv:colour", "remote:test-vlm"}
    # Offline afterwards: the remote captions stay.
    assert map_main(["caption", str(folder), "--captioners", "colour"]) == 0
    assert load_map(folder) == remote_first
    server.respond_with(CHAT, error_reply(400, "model does not take images"))
    assert map_main(["caption", str(folder), "--captioners", "remote", "--base-url",
                     server.base_url, "--model", "test-vlm"]) == 1
    assert "model does not take images" in capsys.readouterr().err
    assert load_map(folder) == remote_first  # a failed run writes nothing
