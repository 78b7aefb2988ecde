"""Zenoh session settings under the network rule: explicit loopback endpoints, no scouting.

Every zenoh session of the project is opened from :func:`zenoh_config`: multicast and gossip
scouting are off whatever a configuration file says, the session listens on and connects to
exactly the endpoints given (a peer never falls back to zenoh's default of listening on every
interface), and each endpoint must be ``tcp/127.0.0.1:PORT`` (or ``tls/127.0.0.1:PORT``)
unless ``allow_non_loopback`` is set, which a deployment with a real router turns on
deliberately (README of the package).
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from lang2ltl2_zenoh.core.errors import EndpointError

__all__ = [
    "LOOPBACK_HOST",
    "MODES",
    "SessionSettings",
    "check_endpoint",
    "open_session",
    "parse_endpoints",
    "zenoh_config",
]

LOOPBACK_HOST = "127.0.0.1"
#: zenoh's session modes a bridge or client may take.
MODES = ("peer", "client", "router")
#: Link protocols accepted: TCP, and TLS over TCP for a real router. Not UDP (multicast-able).
PROTOCOLS = ("tcp", "tls")
_ENDPOINT = re.compile(
    r"(?P<protocol>[a-z]+)/(?P<host>\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9.\-]+):(?P<port>[0-9]{1,5})"
    r"(?P<rest>[?#].*)?")


def check_endpoint(endpoint: str, allow_non_loopback: bool = False) -> str:
    """Return ``endpoint`` stripped if it is a TCP/TLS endpoint this process may use.

    Raises EndpointError naming the endpoint and the form expected: ``tcp/127.0.0.1:PORT``
    (any host only with ``allow_non_loopback``).
    """
    text = endpoint.strip()
    match = _ENDPOINT.fullmatch(text)
    if match is None:
        raise EndpointError(
            f"zenoh endpoint {endpoint!r} is not of the form PROTOCOL/HOST:PORT; "
            f"use e.g. tcp/{LOOPBACK_HOST}:7447")
    if match["protocol"] not in PROTOCOLS:
        raise EndpointError(
            f"zenoh endpoint {endpoint!r} uses {match['protocol']!r}; only "
            f"{' or '.join(PROTOCOLS)} endpoints are allowed (e.g. tcp/{LOOPBACK_HOST}:7447)")
    port = int(match["port"])
    if not 1 <= port <= 65535:
        raise EndpointError(f"zenoh endpoint {endpoint!r}: port {port} is not in 1-65535")
    if match["host"] != LOOPBACK_HOST and not allow_non_loopback:
        raise EndpointError(
            f"zenoh endpoint {endpoint!r} is not on {LOOPBACK_HOST}; this project keeps zenoh "
            f"on loopback (use {match['protocol']}/{LOOPBACK_HOST}:{port}), or set "
            "allow_non_loopback to reach a real router deliberately")
    return text


def parse_endpoints(text: str | Iterable[str], allow_non_loopback: bool = False) -> list[str]:
    """Return the checked endpoints of a comma-separated string (or an iterable of them)."""
    items = text.split(",") if isinstance(text, str) else list(text)
    return [check_endpoint(item, allow_non_loopback) for item in items if item.strip()]


@dataclass(frozen=True)
class SessionSettings:
    """What a zenoh session of the project is opened with.

    ``listen`` and ``connect`` are endpoint lists; ``config_file`` an optional zenoh JSON5
    configuration (TLS certificates, access control) applied first, with the mode, the
    endpoints here (its own are replaced, so every endpoint used is checked) and scouting off
    on top; ``exit_on_failure`` makes opening fail when no connect endpoint
    answers (the command-line client) instead of retrying in the background (the bridge).
    """

    mode: str = "peer"
    listen: tuple[str, ...] = ()
    connect: tuple[str, ...] = ()
    config_file: str = ""
    allow_non_loopback: bool = False
    exit_on_failure: bool = False


def zenoh_config(settings: SessionSettings) -> Any:
    """Return the ``zenoh.Config`` of ``settings`` (scouting off, only the given endpoints).

    Raises EndpointError for a bad endpoint and
    ValueError for an unknown mode or an unreadable configuration file.
    """
    import zenoh

    if settings.mode not in MODES:
        raise ValueError(f"zenoh mode {settings.mode!r} is not one of {', '.join(MODES)}")
    listen = parse_endpoints(settings.listen, settings.allow_non_loopback)
    connect = parse_endpoints(settings.connect, settings.allow_non_loopback)
    if settings.config_file:
        path = Path(settings.config_file)
        if not path.is_file():
            raise ValueError(f"zenoh configuration file {path} does not exist; give the path "
                             "of a zenoh JSON5 configuration or leave it empty")
        try:
            config = zenoh.Config.from_file(str(path))
        except zenoh.ZError as error:
            raise ValueError(f"zenoh configuration file {path} is not usable: {error}") from None
    else:
        config = zenoh.Config()
    config.insert_json5("mode", json.dumps(settings.mode))
    config.insert_json5("scouting/multicast/enabled", "false")
    config.insert_json5("scouting/gossip/enabled", "false")
    config.insert_json5("listen/endpoints", json.dumps(listen))
    config.insert_json5("connect/endpoints", json.dumps(connect))
    config.insert_json5("connect/exit_on_failure", json.dumps(settings.exit_on_failure))
    return config


def open_session(settings: SessionSettings) -> Any:
    """Open and return a ``zenoh.Session`` with :func:`zenoh_config` of ``settings``."""
    import zenoh

    return zenoh.open(zenoh_config(settings))
