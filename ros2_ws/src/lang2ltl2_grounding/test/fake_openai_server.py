"""A local OpenAI-compatible server for the remote backends' tests, on 127.0.0.1 only.

It speaks the wire format the backends use: ``POST /v1/chat/completions`` (text, and vision:
a user message whose content is a list of ``text`` and ``image_url`` parts) and ``POST
/v1/embeddings``. Every answer is scripted by the test, per route, in order::

    with FakeOpenAIServer() as server:
        server.script("chat/completions", error_reply(503), chat_reply('{"x": 1}'))
        server.script("embeddings", embeddings_reply([[1.0, 0.0]]))
        client = OpenAICompatibleClient(RemoteOptions(server.base_url, "fake-model"))
        ...
        assert server.requests[0].route == "chat/completions"

A responder is a :class:`Reply` or a function of the :class:`RecordedRequest` returning one
(to answer from what was asked, e.g. embeddings of the texts sent). A route with nothing left
in its script answers with :meth:`FakeOpenAIServer.respond_with`'s default, else HTTP 501
(not retried by the client, so a test that asks more than it scripted fails at once) and the
request is counted in ``unscripted``. :func:`closed_port_url` gives the URL of a server that
is down. Use it from any test of this folder: ``from fake_openai_server import ...`` (the
folder's conftest puts it on ``sys.path``), or the :func:`fake_openai_server` fixture.
"""

from __future__ import annotations

import base64
import json
import socket
import threading
from collections import defaultdict, deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import pytest

__all__ = [
    "CHAT",
    "EMBEDDINGS",
    "FakeOpenAIServer",
    "RecordedRequest",
    "Reply",
    "Responder",
    "chat_reply",
    "closed_port_url",
    "decode_data_url",
    "embeddings_reply",
    "error_reply",
    "fake_openai_server",
    "raw_reply",
    "slow",
]

#: The routes, relative to ``base_url``.
CHAT = "chat/completions"
EMBEDDINGS = "embeddings"
_API_PREFIX = "/v1/"


@dataclass(frozen=True)
class Reply:
    """One HTTP answer: status, body (bytes, or JSON-encoded if not bytes), headers, delay."""

    status: int = 200
    body: Any = b""
    headers: tuple[tuple[str, str], ...] = ()
    #: Seconds to wait before sending anything (a slow server); closing the server cuts it.
    delay_s: float = 0.0

    def encoded(self) -> bytes:
        """Return the body as bytes."""
        if isinstance(self.body, bytes):
            return self.body
        return json.dumps(self.body).encode("utf-8")


@dataclass
class RecordedRequest:
    """What the server received: path, route, headers (lower-case names) and JSON body."""

    path: str
    route: str
    headers: dict[str, str]
    raw: bytes
    body: Any = None

    @property
    def messages(self) -> list[dict[str, Any]]:
        """The chat messages of a chat request (empty for other requests)."""
        if isinstance(self.body, dict) and isinstance(self.body.get("messages"), list):
            return list(self.body["messages"])
        return []

    @property
    def last_user_text(self) -> str:
        """The text of the last user message (its text parts joined, for a vision request)."""
        for message in reversed(self.messages):
            if message.get("role") == "user":
                return _text_of(message.get("content"))
        return ""

    @property
    def image_urls(self) -> list[str]:
        """The ``image_url`` URLs of every message (data: URLs for inline images), in order."""
        urls = []
        for message in self.messages:
            content = message.get("content")
            if isinstance(content, list):
                urls.extend(part["image_url"]["url"] for part in content
                            if isinstance(part, dict) and part.get("type") == "image_url")
        return urls

    @property
    def inputs(self) -> list[str]:
        """The texts of an embeddings request (a single string input as a list of one)."""
        if not isinstance(self.body, dict):
            return []
        value = self.body.get("input", [])
        return [value] if isinstance(value, str) else list(value)


#: A scripted answer, or a function of the request returning one.
Responder = Reply | Callable[[RecordedRequest], Reply]


def chat_reply(content: str, *, model: str = "fake-model") -> Reply:
    """Return a chat completion whose first choice's message says ``content``."""
    return Reply(body={
        "id": "chatcmpl-fake", "object": "chat.completion", "model": model,
        "choices": [{"index": 0, "finish_reason": "stop",
                     "message": {"role": "assistant", "content": content}}],
    })


def embeddings_reply(vectors: Sequence[Sequence[float]], *, model: str = "fake-embed") -> Reply:
    """Return an embeddings answer with one ``data`` row per vector (indices in order)."""
    return Reply(body={
        "object": "list", "model": model,
        "data": [{"object": "embedding", "index": index, "embedding": list(vector)}
                 for index, vector in enumerate(vectors)],
    })


def error_reply(status: int, message: str = "scripted failure",
                retry_after: float | None = None) -> Reply:
    """Return an OpenAI-style error answer (``{"error": {"message": ...}}``)."""
    headers = (("Retry-After", f"{retry_after:g}"),) if retry_after is not None else ()
    return Reply(status=status, body={"error": {"message": message, "type": "fake_error"}},
                 headers=headers)


def raw_reply(body: bytes, status: int = 200, content_type: str = "application/json") -> Reply:
    """Return an answer with exactly these bytes (malformed JSON, HTML...)."""
    return Reply(status=status, body=body, headers=(("Content-Type", content_type),))


def slow(reply: Reply, delay_s: float) -> Reply:
    """Return ``reply`` sent only after ``delay_s`` seconds."""
    return Reply(reply.status, reply.body, reply.headers, delay_s)


def decode_data_url(url: str) -> tuple[str, bytes]:
    """Return the media type and bytes of a ``data:<type>;base64,<data>`` URL."""
    if not url.startswith("data:") or ";base64," not in url:
        raise ValueError(f"not a base64 data URL: {url[:40]!r}")
    header, data = url[5:].split(";base64,", 1)
    return header, base64.b64decode(data)


@dataclass
class _Route:
    queue: deque[Responder] = field(default_factory=deque)
    default: Responder | None = None


class FakeOpenAIServer:
    """An OpenAI-compatible HTTP server in a thread, answering from per-route scripts.

    Args:
        host: the address to bind; only loopback addresses are accepted.

    """

    def __init__(self, host: str = "127.0.0.1") -> None:
        if not host.startswith("127."):
            raise ValueError(f"the fake server binds loopback only, not {host!r}")
        self.requests: list[RecordedRequest] = []
        self.unscripted: list[RecordedRequest] = []
        self._routes: dict[str, _Route] = defaultdict(_Route)
        self._lock = threading.Lock()
        self._closing = threading.Event()
        self._httpd = _Server((host, 0), _handler_for(self))
        port = self._httpd.server_address[1]
        self.base_url = f"http://{host}:{port}/v1"
        self._thread = threading.Thread(target=self._httpd.serve_forever, args=(0.02,),
                                        daemon=True, name=f"fake-openai-{port}")
        self._thread.start()

    def script(self, route: str, *responders: Responder) -> FakeOpenAIServer:
        """Queue answers for ``route`` (``CHAT`` or ``EMBEDDINGS``), used once each, in order."""
        with self._lock:
            self._routes[route.strip("/")].queue.extend(responders)
        return self

    def respond_with(self, route: str, responder: Responder | None) -> FakeOpenAIServer:
        """Answer ``route`` with ``responder`` whenever its script is empty (None: HTTP 501)."""
        with self._lock:
            self._routes[route.strip("/")].default = responder
        return self

    def requests_to(self, route: str) -> list[RecordedRequest]:
        """The requests received on ``route``, in order."""
        return [request for request in self.requests if request.route == route.strip("/")]

    def close(self) -> None:
        """Stop serving, cut short any scripted delay, and free the port."""
        self._closing.set()
        self._httpd.shutdown()
        self._httpd.server_close()
        self._thread.join(timeout=5)

    def __enter__(self) -> FakeOpenAIServer:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    def _answer(self, request: RecordedRequest) -> Reply:
        with self._lock:
            self.requests.append(request)
            if request.route not in (CHAT, EMBEDDINGS):
                return error_reply(404, f"fake server: no route {request.path}")
            route = self._routes[request.route]
            responder = route.queue.popleft() if route.queue else route.default
            if responder is None:
                self.unscripted.append(request)
                return error_reply(501, f"fake server: no reply scripted for {request.route}")
        return responder(request) if callable(responder) else responder

    def _wait(self, seconds: float) -> None:
        self._closing.wait(seconds)


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    block_on_close = False


def _handler_for(server: FakeOpenAIServer) -> type[BaseHTTPRequestHandler]:
    class Handler(BaseHTTPRequestHandler):
        protocol_version = "HTTP/1.1"

        def do_POST(self) -> None:  # noqa: N802 - http.server's name
            length = int(self.headers.get("Content-Length") or 0)
            raw = self.rfile.read(length) if length else b""
            try:
                body = json.loads(raw.decode("utf-8")) if raw else None
            except (UnicodeDecodeError, json.JSONDecodeError):
                body = None
            route = self.path[len(_API_PREFIX):] if self.path.startswith(_API_PREFIX) else ""
            request = RecordedRequest(
                path=self.path, route=route.strip("/"), raw=raw, body=body,
                headers={name.lower(): value for name, value in self.headers.items()})
            reply = server._answer(request)
            if reply.delay_s:
                server._wait(reply.delay_s)
            data = reply.encoded()
            try:
                self.send_response(reply.status)
                names = {name.lower() for name, _ in reply.headers}
                if "content-type" not in names:
                    self.send_header("Content-Type", "application/json")
                for name, value in reply.headers:
                    self.send_header(name, value)
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)
            except (BrokenPipeError, ConnectionResetError):
                pass  # the client gave up (its timeout): nothing to answer to

        def log_message(self, *args: object) -> None:
            pass  # keep the test output quiet

    return Handler


def _text_of(content: Any) -> str:
    """Return the text of a message's content: a string, or the text parts of a list."""
    if isinstance(content, str):
        return content
    if isinstance(content, list):
        return "\n".join(str(part.get("text", "")) for part in content
                         if isinstance(part, dict) and part.get("type") == "text")
    return ""


def closed_port_url() -> str:
    """Return a ``base_url`` on 127.0.0.1 where nothing listens (a server that is down)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    return f"http://127.0.0.1:{port}/v1"


@pytest.fixture()
def fake_openai_server() -> Iterator[FakeOpenAIServer]:
    """A running :class:`FakeOpenAIServer`, closed after the test."""
    with FakeOpenAIServer() as server:
        yield server
