"""The Lang2LTL-2 project's own ``ros2`` command: ros2cli's syntax for a venv without ros2cli.

Used only where no real ``ros2`` is on PATH (see ``env.sh``). Verbs live one module each:
``topic``, ``service``, ``node_verbs``, ``interface``, ``bag``; ``message_yaml`` converts between
YAML and messages through each message's own introspection.
"""

__all__ = ['__version__']

__version__ = '0.1.0'
