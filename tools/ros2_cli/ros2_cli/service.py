"""``ros2 service``: list, type, call."""

from __future__ import annotations

import argparse
import time
from typing import Any

from ros2_cli import ros_session
from ros2_cli.errors import CliError
from ros2_cli.interfaces import get_service_class
from ros2_cli.message_yaml import message_to_yaml, yaml_to_message

#: Our bound on waiting for a service to appear (ros2cli waits forever).
DEFAULT_SERVICE_WAIT_SECONDS = 10.0


def add_arguments(subparsers: Any) -> None:
    """Register ``ros2 service`` and its verbs."""
    service = subparsers.add_parser('service', help='Various service related sub-commands')
    verbs = service.add_subparsers(dest='verb', metavar='Commands')
    verbs.required = True

    listing = verbs.add_parser('list', help='Output a list of available services')
    listing.add_argument('-t', '--show-types', action='store_true',
                         help='Additionally show the service type')
    listing.add_argument('-c', '--count-services', action='store_true',
                         help='Only display the number of services discovered')
    listing.add_argument('--include-hidden-services', action='store_true',
                         help='Consider hidden services as well')
    listing.add_argument('--spin-time', type=float, default=ros_session.DEFAULT_SPIN_TIME)
    listing.set_defaults(handler=list_main)

    type_verb = verbs.add_parser('type', help="Output a service's type")
    type_verb.add_argument('service_name')
    type_verb.add_argument('--spin-time', type=float, default=ros_session.DEFAULT_SPIN_TIME)
    type_verb.set_defaults(handler=type_main)

    call = verbs.add_parser('call', help='Call a service')
    call.add_argument('service_name',
                      help="Name of the ROS service to call (e.g. '/add_two_ints')")
    call.add_argument('service_type', help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    call.add_argument('values', nargs='?', default='{}',
                      help="Values to fill the request with in YAML format (e.g. '{a: 1, b: 2}')")
    call.add_argument('-r', '--rate', type=float, default=None,
                      help='Repeat the call at this rate in Hz; Ctrl-C stops')
    call.add_argument('--wait-timeout', type=float, default=DEFAULT_SERVICE_WAIT_SECONDS,
                      help='Give up if the service does not appear within this many seconds '
                           f'(default {DEFAULT_SERVICE_WAIT_SECONDS:g}; negative waits forever)')
    call.add_argument('--response-timeout', type=float, default=-1.0,
                      help='Give up if the response takes longer (seconds; default: wait)')
    call.add_argument('--yaml', action='store_true',
                      help='Print the response as YAML instead of its repr (our extension)')
    call.set_defaults(handler=call_main)


def _visible(name: str, include_hidden: bool) -> bool:
    return include_hidden or not any(part.startswith('_') for part in name.split('/') if part)


def _services(node: Any, include_hidden: bool) -> list[tuple[str, list[str]]]:
    return sorted((name, sorted(types)) for name, types in node.get_service_names_and_types()
                  if _visible(name, include_hidden))


def list_main(args: argparse.Namespace) -> int:
    """``ros2 service list [-t] [-c]``."""
    with ros_session.ros_node('service') as node:
        services = ros_session.settle_graph(
            node, lambda: _services(node, args.include_hidden_services), args.spin_time)
        if args.count_services:
            print(len(services))
            return 0
        for name, types in services:
            print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def type_main(args: argparse.Namespace) -> int:
    """``ros2 service type NAME``."""
    with ros_session.ros_node('service') as node:
        name = ros_session.expand_topic_name(node, args.service_name)

        def query() -> list[str]:
            return next((types for each, types in node.get_service_names_and_types()
                         if each == name), [])

        ros_session.spin_for(node, args.spin_time, until=lambda: bool(query()))
        types = query()
        if not types:
            raise CliError(f"Unknown service '{name}'")
        for each in types:
            print(each)
    return 0


def _wait_for_service(node: Any, client: Any, name: str, wait_timeout: float) -> None:
    start = time.monotonic()
    while not client.wait_for_service(timeout_sec=1.0):
        if ros_session.stopped(node):
            raise KeyboardInterrupt
        if wait_timeout >= 0 and time.monotonic() - start >= wait_timeout:
            raise CliError(
                f"service '{name}' is not available after {wait_timeout:g} s; is the node that "
                "serves it running on this ROS_DOMAIN_ID? ('ros2 service list' shows what is "
                'there; --wait-timeout sets the wait)'
            )
        print('waiting for service to become available...', flush=True)


def call_main(args: argparse.Namespace) -> int:
    """``ros2 service call NAME TYPE [YAML]``: prints the request and the response like ros2cli."""
    service_class = get_service_class(args.service_type)
    request = yaml_to_message(service_class.Request, args.values)
    if args.rate is not None and args.rate <= 0:
        raise CliError(f'--rate must be positive; got {args.rate:g}')
    with ros_session.ros_node('service') as node:
        name = ros_session.expand_topic_name(node, args.service_name)
        client = node.create_client(service_class, name)
        try:
            _wait_for_service(node, client, name, args.wait_timeout)
            while True:
                started = time.monotonic()
                print(f'requester: making request: {request!r}\n', flush=True)
                future = client.call_async(request)
                ros_session.spin_for(node, args.response_timeout, until=future.done)
                if not future.done():
                    client.remove_pending_request(future)
                    if ros_session.stopped(node):
                        raise KeyboardInterrupt
                    raise CliError(f"no response from '{name}' within "
                                   f'{args.response_timeout:g} s')
                response = future.result()
                if response is None:
                    raise CliError(f"the call to '{name}' failed: {future.exception()!r}")
                if args.yaml:
                    print(f'response:\n{message_to_yaml(response)}', flush=True)
                else:
                    print(f'response:\n{response!r}\n', flush=True)
                if args.rate is None or ros_session.stopped(node):
                    break
                ros_session.spin_for(node, max(0.0, 1.0 / args.rate
                                               - (time.monotonic() - started)))
        except KeyboardInterrupt:
            return 0
        finally:
            node.destroy_client(client)
    return 0
