"""Core tier: endpoints under the network rule, keys and allow-lists, layouts, CDR, the client."""

from __future__ import annotations

import json
import subprocess
import sys
import threading

import pytest
import zenoh
from lang2ltl2_zenoh.client import GroundingClient, response_json
from lang2ltl2_zenoh.core import cdr
from lang2ltl2_zenoh.core.errors import (
    BridgeConfigError,
    EndpointError,
    PayloadTooLargeError,
    ServerUnavailableError,
    ZenohBridgeError,
)
from lang2ltl2_zenoh.core.keys import check_topics, key_expression, liveliness_key
from lang2ltl2_zenoh.core.layout import bridge_layout
from lang2ltl2_zenoh.core.query import (
    GROUND_REQUEST_TYPE,
    GROUND_RESPONSE_TYPE,
    check_payload_size,
    ground_command_query,
)
from lang2ltl2_zenoh.core.session import (
    SessionSettings,
    check_endpoint,
    open_session,
    zenoh_config,
)
from zenoh_support import endpoint, free_port, wait_for

LAYOUT_DEFAULTS = dict(
    mode="peer", listen="tcp/127.0.0.1:7447", connect="", namespace="", export_topics="plan",
    import_topics="nl_command", serve_ground_command=True, ground_over_zenoh=False,
    grounding_namespace="", max_payload_bytes=4096, allow_non_loopback=False,
    zenoh_config_file="")


def test_importing_the_core_and_the_client_does_not_import_rclpy() -> None:
    code = ("import sys, lang2ltl2_zenoh.client, lang2ltl2_zenoh.core.layout; "
            "print('rclpy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("good", ["tcp/127.0.0.1:7447", " tcp/127.0.0.1:1 ",
                                  "tls/127.0.0.1:7447"])
def test_loopback_tcp_endpoints_are_accepted(good: str) -> None:
    assert check_endpoint(good) == good.strip()


@pytest.mark.parametrize(("bad", "says"), [
    ("tcp/0.0.0.0:7447", "not on 127.0.0.1"), ("tcp/[::]:7447", "not on 127.0.0.1"),
    ("tcp/localhost:7447", "not on 127.0.0.1"), ("tcp/192.168.1.5:7447", "not on 127.0.0.1"),
    ("udp/127.0.0.1:7447", "only tcp or tls"), ("tcp/127.0.0.1", "PROTOCOL/HOST:PORT"),
    ("tcp/127.0.0.1:70000", "not in 1-65535"), ("127.0.0.1:7447", "PROTOCOL/HOST:PORT")])
def test_other_endpoints_are_refused_with_the_form_to_use(bad: str, says: str) -> None:
    with pytest.raises(EndpointError, match=says):
        check_endpoint(bad)


def test_a_remote_router_needs_allow_non_loopback() -> None:
    assert check_endpoint("tls/router.example.org:7447", allow_non_loopback=True)


def test_the_zenoh_config_has_scouting_off_and_only_the_given_endpoints(tmp_path) -> None:
    config = zenoh_config(SessionSettings(listen=("tcp/127.0.0.1:7447",)))
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    assert json.loads(config.get_json("scouting/gossip/enabled")) is False
    assert json.loads(config.get_json("listen/endpoints")) == ["tcp/127.0.0.1:7447"]
    assert json.loads(config.get_json("connect/endpoints")) == []
    # A configuration file cannot turn scouting back on nor smuggle in a wildcard listener.
    file = tmp_path / "zenoh.json5"
    file.write_text('{scouting: {multicast: {enabled: true}}, listen: {endpoints: '
                    '["tcp/0.0.0.0:7447"]}}')
    config = zenoh_config(SessionSettings(config_file=str(file)))
    assert json.loads(config.get_json("listen/endpoints")) == []
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    file.write_text('{scouting: {multicast: {enabled: true}, gossip: {enabled: true}}}')
    config = zenoh_config(SessionSettings(config_file=str(file), connect=("tcp/127.0.0.1:1",)))
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    assert json.loads(config.get_json("scouting/gossip/enabled")) is False
    with pytest.raises(ValueError, match="does not exist"):
        zenoh_config(SessionSettings(config_file=str(tmp_path / "missing.json5")))


def test_keys_live_under_the_namespace_and_only_allow_listed_names_get_one() -> None:
    assert key_expression("/spot1", "plan") == "lang2ltl2/spot1/plan"
    assert key_expression("fleet/spot2/", "nl_command") == "lang2ltl2/fleet/spot2/nl_command"
    assert key_expression("", "ground_command") == "lang2ltl2/ground_command"
    assert liveliness_key("spot1") == "lang2ltl2/spot1/zenoh_bridge"
    with pytest.raises(BridgeConfigError, match="allow-list"):
        key_expression("spot1", "semantic_map")
    with pytest.raises(BridgeConfigError, match="not a ROS namespace"):
        key_expression("spot 1", "plan")
    with pytest.raises(BridgeConfigError, match="'robot_pose', not on the bridge's allow-list"):
        check_topics("plan, robot_pose", "export_topics")
    assert check_topics(" plan , /task_status,", "export_topics") == ["plan", "task_status"]


def test_a_layout_declares_exactly_what_its_parameters_name() -> None:
    layout = bridge_layout(**{**LAYOUT_DEFAULTS, "namespace": "/spot1"})
    assert layout.exports == {"plan": "lang2ltl2/spot1/plan"}
    assert layout.imports == {"nl_command": "lang2ltl2/spot1/nl_command"}
    assert layout.served_key == "lang2ltl2/spot1/ground_command"
    assert layout.remote_grounding_key is None
    robot = bridge_layout(**{**LAYOUT_DEFAULTS, "namespace": "robot1", "listen": "",
                             "connect": "tcp/127.0.0.1:7447", "serve_ground_command": False,
                             "ground_over_zenoh": True, "grounding_namespace": "server"})
    assert robot.served_key is None
    assert robot.remote_grounding_key == "lang2ltl2/server/ground_command"
    assert robot.remote_liveliness_key == "lang2ltl2/server/zenoh_bridge"


@pytest.mark.parametrize(("change", "says"), [
    ({"listen": ""}, "no zenoh endpoint"),
    ({"export_topics": "plan,nl_command"}, "one direction only"),
    ({"ground_over_zenoh": True}, "both true"),
    ({"export_topics": "semantic_map"}, "allow-list"),
    ({"max_payload_bytes": 10}, "at least 1024"),
    ({"listen": "tcp/0.0.0.0:7447"}, "not on 127.0.0.1")])
def test_contradicting_or_unsafe_parameters_are_refused(change: dict, says: str) -> None:
    with pytest.raises((BridgeConfigError, EndpointError), match=says):
        bridge_layout(**{**LAYOUT_DEFAULTS, **change})


def test_payloads_over_the_limit_are_refused() -> None:
    check_payload_size(b"x" * 100, 100, "a plan message")
    with pytest.raises(PayloadTooLargeError, match="101 bytes, over the limit of 100"):
        check_payload_size(b"x" * 101, 100, "a plan message")


def test_cdr_round_trip_matches_what_rclpy_writes() -> None:
    """The client's rosbags CDR and the bridge's rclpy CDR are the same bytes."""
    from lang2ltl2_msgs.msg import GroundedLTL, LandmarkCandidate, SymbolGrounding
    from lang2ltl2_msgs.srv import GroundCommand
    from rclpy.serialization import serialize_message

    request = cdr.new(GROUND_REQUEST_TYPE, command="go to the bakery")
    assert cdr.encode(request, GROUND_REQUEST_TYPE) == serialize_message(
        GroundCommand.Request(command="go to the bakery"))
    ros = GroundCommand.Response(success=True, result=GroundedLTL(
        command="go to the bakery", ltl="F bakery", groundings=[SymbolGrounding(
            symbol="a", landmark_id="bakery", score=0.75,
            candidates=[LandmarkCandidate(landmark_id="bakery", score=0.75)])]))
    decoded = cdr.decode(serialize_message(ros), GROUND_RESPONSE_TYPE)
    assert decoded.result.ltl == "F bakery"
    assert decoded.result.groundings[0].candidates[0].score == 0.75
    with pytest.raises(ValueError, match="not a CDR lang2ltl2_msgs/msg/Plan"):
        cdr.decode(b"\x00\x01", "lang2ltl2_msgs/msg/Plan")


class FakeServer:
    """A zenoh queryable answering ground_command as a bridge would (CDR in, CDR out)."""

    def __init__(self, port: int, error: str = "") -> None:
        self.session = open_session(SessionSettings(listen=(endpoint(port),)))
        self.commands: list[str] = []
        self.error = error
        self.queryable = self.session.declare_queryable(
            "lang2ltl2/ground_command", self._on_query)

    def _on_query(self, query: zenoh.Query) -> None:
        command = cdr.decode(query.payload.to_bytes(), GROUND_REQUEST_TYPE).command
        self.commands.append(command)
        if self.error:
            query.reply_err(self.error)
            return
        result = cdr.new("lang2ltl2_msgs/msg/GroundedLTL", **{
            **_empty_grounded_fields(), "command": command, "success": True,
            "ltl": "F bakery", "lifted_ltl": "F a", "lifted_command": "go to a"})
        response = cdr.new(GROUND_RESPONSE_TYPE, success=True, error="", result=result)
        query.reply(query.key_expr, cdr.encode(response, GROUND_RESPONSE_TYPE))

    def close(self) -> None:
        self.session.close()


def _empty_grounded_fields() -> dict:
    store = cdr.typestore()
    empty = {"string": "", "bool": False, "float64": 0.0, "uint64": 0}
    fields = {}
    for name, (kind, detail) in store.fielddefs["lang2ltl2_msgs/msg/GroundedLTL"][1]:
        if name == "header":
            stamp = store.types["builtin_interfaces/msg/Time"](sec=0, nanosec=0)
            fields[name] = store.types["std_msgs/msg/Header"](stamp=stamp, frame_id="map")
        elif detail[0] if isinstance(detail, tuple) else False:
            fields[name] = [] if kind != 1 else empty[detail[0]]
        else:
            fields[name] = []
    for name, (kind, detail) in store.fielddefs["lang2ltl2_msgs/msg/GroundedLTL"][1]:
        if kind == 1:  # a base type
            fields[name] = empty[detail[0]]
    return fields


def test_the_client_grounds_through_a_queryable_and_prints_the_cli_shape() -> None:
    port = free_port()
    server = FakeServer(port)
    try:
        with GroundingClient([endpoint(port)], timeout_s=5.0) as client:
            response = client.ground("go to the bakery")
        answer = response_json(response)
        assert server.commands == ["go to the bakery"]
        assert answer["success"] and answer["ltl"] == "F bakery"
        assert answer["lifted_ltl"] == "F a" and answer["command"] == "go to the bakery"
        assert set(answer) == {"success", "error", "command", "lifted_command", "lifted_ltl",
                               "ltl", "predicates", "groundings", "map_name", "timings_ms",
                               "confidence", "weakest_part"}
    finally:
        server.close()


def test_the_client_passes_on_a_server_refusal_and_says_when_nobody_is_there() -> None:
    port = free_port()
    server = FakeServer(port, error="the grounding nodes are not running")
    try:
        with GroundingClient([endpoint(port)], timeout_s=5.0) as client:
            with pytest.raises(ServerUnavailableError, match="refused: the grounding nodes"):
                client.ground("go")
            server.close()
            assert wait_for(lambda: _unreachable(client))
    finally:
        if not server.session.is_closed():
            server.close()
    with pytest.raises(ZenohBridgeError, match="cannot reach a zenoh peer"):
        GroundingClient([endpoint(free_port())], timeout_s=1.0)


def _unreachable(client: GroundingClient) -> bool:
    try:
        client.ground("go")
    except ServerUnavailableError as error:
        return "no grounding server is reachable" in str(error)
    return False


def test_a_request_over_the_limit_is_never_sent() -> None:
    port = free_port()
    server = FakeServer(port)
    try:
        session = open_session(SessionSettings(mode="client", connect=(endpoint(port),),
                                               exit_on_failure=True))
        try:
            with pytest.raises(PayloadTooLargeError):
                ground_command_query(session, "lang2ltl2/ground_command", b"x" * 5000, 5.0, 4096)
        finally:
            session.close()
        assert server.commands == []
    finally:
        server.close()


def test_a_slow_server_gives_a_timeout_sentence() -> None:
    port = free_port()
    session = open_session(SessionSettings(listen=(endpoint(port),)))
    held: list[zenoh.Query] = []
    release = threading.Event()
    session.declare_queryable("lang2ltl2/ground_command", held.append)
    try:
        client_session = open_session(SessionSettings(mode="client", connect=(endpoint(port),),
                                                      exit_on_failure=True))
        try:
            with pytest.raises(ServerUnavailableError, match="did not answer within 1 s"):
                ground_command_query(client_session, "lang2ltl2/ground_command", b"\x00\x01",
                                     1.0, 4096)
        finally:
            client_session.close()
    finally:
        release.set()
        for query in held:
            query.drop()
        session.close()
