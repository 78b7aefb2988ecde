"""``ros2 node list``."""

from __future__ import annotations

import argparse
from typing import Any

from ros2_cli import ros_session


def add_arguments(subparsers: Any) -> None:
    """Register ``ros2 node`` and its verbs."""
    node_parser = subparsers.add_parser('node', help='Various node related sub-commands')
    verbs = node_parser.add_subparsers(dest='verb', metavar='Commands')
    verbs.required = True
    listing = verbs.add_parser('list', help='Output a list of available nodes')
    listing.add_argument('-a', '--all', action='store_true',
                         help='Display all nodes even hidden ones')
    listing.add_argument('-c', '--count-nodes', action='store_true',
                         help='Only display the number of nodes discovered')
    listing.add_argument('--spin-time', type=float, default=ros_session.DEFAULT_SPIN_TIME)
    listing.set_defaults(handler=list_main)


def _full_name(name: str, namespace: str) -> str:
    return f"{namespace.rstrip('/')}/{name}"


def list_main(args: argparse.Namespace) -> int:
    """``ros2 node list [-a] [-c]``."""
    with ros_session.ros_node('node') as node:
        own = node.get_fully_qualified_name()

        def query() -> list[str]:
            names = {_full_name(name, namespace)
                     for name, namespace in node.get_node_names_and_namespaces()}
            names.discard(own)
            return sorted(each for each in names
                          if args.all or not each.rsplit('/', 1)[-1].startswith('_'))

        names = ros_session.settle_graph(node, query, args.spin_time)
        if args.count_nodes:
            print(len(names))
            return 0
        for each in names:
            print(each)
    return 0
