"""The one error type of the ros2 command: its message is what the user reads."""


class CliError(Exception):
    """A failure the user can act on; the command prints the message and exits non-zero."""


class UnknownTypeError(CliError):
    """A type string names no importable message or service type."""


class MessageYamlError(CliError):
    """YAML text does not describe a message of the requested type."""
