"""``ros2 interface show TYPE`` (and ``list`` of one package's types via ``package``)."""

from __future__ import annotations

import argparse
import importlib
from typing import Any

from ros2_cli.errors import CliError
from ros2_cli.interfaces import interface_text


def add_arguments(subparsers: Any) -> None:
    """Register ``ros2 interface`` and its verbs."""
    interface = subparsers.add_parser('interface', help='Show information about ROS interfaces')
    verbs = interface.add_subparsers(dest='verb', metavar='Commands')
    verbs.required = True
    show = verbs.add_parser('show', help='Output the interface definition')
    show.add_argument('type', help="Interface type (e.g. 'std_msgs/msg/String')")
    show.set_defaults(handler=show_main)
    package = verbs.add_parser('package', help='Output a list of interfaces in a package')
    package.add_argument('package_name')
    package.set_defaults(handler=package_main)


def show_main(args: argparse.Namespace) -> int:
    """Print the installed definition file of a type, comments and all."""
    text = interface_text(args.type)
    print(text, end='' if text.endswith('\n') else '\n')
    return 0


def package_main(args: argparse.Namespace) -> int:
    """Print ``pkg/kind/Name`` for every msg, srv and action type of a package."""
    found = []
    for kind in ('msg', 'srv', 'action'):
        try:
            module = importlib.import_module(f'{args.package_name}.{kind}')
        except ModuleNotFoundError:
            continue
        for name in dir(module):
            value = getattr(module, name)
            if name.startswith('_') or not isinstance(value, type):
                continue
            if kind == 'msg' and hasattr(value, 'get_fields_and_field_types'):
                found.append(f'{args.package_name}/{kind}/{name}')
            elif kind == 'srv' and hasattr(value, 'Request'):
                found.append(f'{args.package_name}/{kind}/{name}')
            elif kind == 'action' and hasattr(value, 'Goal'):
                found.append(f'{args.package_name}/{kind}/{name}')
    if not found:
        raise CliError(f"Unknown package '{args.package_name}' (no Python interfaces found)")
    for each in sorted(found):
        print(each)
    return 0
