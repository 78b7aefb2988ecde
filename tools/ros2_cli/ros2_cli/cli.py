"""The ``ros2`` entry point: ros2cli's ``ros2 <command> <verb> ...`` syntax."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ros2_cli import bag, interface, node_verbs, service, topic
from ros2_cli.errors import CliError


def build_parser() -> argparse.ArgumentParser:
    """Build the whole command tree."""
    parser = argparse.ArgumentParser(
        prog='ros2',
        description="ros2 is an extensible command-line tool for ROS 2 (the Lang2LTL-2 "
                    "project's own implementation of ros2cli's syntax; see "
                    'tools/ros2_cli/README.md).',
    )
    commands = parser.add_subparsers(dest='command', metavar='Commands')
    commands.required = True
    for module in (bag, interface, node_verbs, service, topic):
        module.add_arguments(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the command line, run the verb, turn CliError into a message and exit code 1."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.handler(args) or 0)
    except CliError as error:
        print(f'ros2 {args.command} {getattr(args, "verb", "")}: error: {error}',
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
