"""Type strings (``pkg/msg/Name``, ``pkg/srv/Name``, ``pkg/Name``) to Python classes, and back."""

from __future__ import annotations

import importlib
import os
import re
from pathlib import Path
from typing import Any

from ros2_cli.errors import CliError, UnknownTypeError

_TYPE_PATTERN = re.compile(
    r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg|srv|action)/)?([A-Za-z][A-Za-z0-9_]*)$')
_KIND_FILE_SUFFIX = {'msg': '.msg', 'srv': '.srv', 'action': '.action'}


def split_type_name(type_name: str) -> tuple[str, str | None, str]:
    """Split ``pkg/msg/Name`` or ``pkg/Name`` into (package, kind or None, name)."""
    match = _TYPE_PATTERN.match(type_name.strip())
    if match is None:
        raise UnknownTypeError(
            f"'{type_name}' is not a type name; write it as package/msg/Name, "
            'package/srv/Name or package/Name (e.g. std_msgs/msg/String)'
        )
    return match.group(1), match.group(2), match.group(3)


def _import_interface(package: str, kind: str, name: str) -> Any | None:
    try:
        module = importlib.import_module(f'{package}.{kind}')
    except ModuleNotFoundError as error:
        if error.name in (package, f'{package}.{kind}'):
            return None
        raise
    return getattr(module, name, None)


def _available(package: str, kind: str) -> list[str]:
    try:
        module = importlib.import_module(f'{package}.{kind}')
    except ModuleNotFoundError:
        return []
    return sorted(
        attribute
        for attribute in dir(module)
        if not attribute.startswith('_') and attribute[:1].isupper()
        and not attribute.endswith(('_Request', '_Response', '_Event', '_Goal', '_Result',
                                    '_Feedback', '_SendGoal', '_GetResult', '_FeedbackMessage'))
    )


def _package_missing_error(type_name: str, package: str) -> UnknownTypeError:
    return UnknownTypeError(
        f"unknown type '{type_name}': no Python package '{package}' is installed "
        '(is it built, and is env.sh sourced?)'
    )


def _name_missing_error(type_name: str, package: str, kind: str, name: str) -> UnknownTypeError:
    known = _available(package, kind)
    known_text = ', '.join(known) if known else 'none'
    return UnknownTypeError(
        f"unknown type '{type_name}': package '{package}' has no {kind} '{name}'; "
        f'its {kind} types are: {known_text}'
    )


def _package_exists(package: str) -> bool:
    try:
        importlib.import_module(package)
    except ModuleNotFoundError:
        return False
    return True


def get_message_class(type_name: str) -> Any:
    """Return the generated Python class of message type ``type_name``."""
    package, kind, name = split_type_name(type_name)
    if kind not in (None, 'msg'):
        raise UnknownTypeError(f"'{type_name}' is a {kind} type; a message type is needed here "
                               '(package/msg/Name)')
    message_class = _import_interface(package, 'msg', name)
    if message_class is None or not hasattr(message_class, 'get_fields_and_field_types'):
        if not _package_exists(package):
            raise _package_missing_error(type_name, package)
        raise _name_missing_error(type_name, package, 'msg', name)
    return message_class


def get_service_class(type_name: str) -> Any:
    """Return the generated Python class of service type ``type_name``."""
    package, kind, name = split_type_name(type_name)
    if kind not in (None, 'srv'):
        raise UnknownTypeError(f"'{type_name}' is a {kind} type; a service type is needed here "
                               '(package/srv/Name)')
    service_class = _import_interface(package, 'srv', name)
    if service_class is None or not hasattr(service_class, 'Request'):
        if not _package_exists(package):
            raise _package_missing_error(type_name, package)
        raise _name_missing_error(type_name, package, 'srv', name)
    return service_class


def type_name_of(interface_class: Any) -> str:
    """Return ``pkg/kind/Name`` for a generated message or service class."""
    module_parts = interface_class.__module__.split('.')
    return f'{module_parts[0]}/{module_parts[1]}/{interface_class.__name__}'


def _share_directories() -> list[Path]:
    directories = []
    for prefix in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if prefix:
            directories.append(Path(prefix) / 'share')
    return directories


def find_interface_file(type_name: str) -> Path:
    """Return the installed ``.msg``/``.srv``/``.action`` file of ``type_name``."""
    package, kind, name = split_type_name(type_name)
    kinds = [kind] if kind else ['msg', 'srv', 'action']
    try:
        from ament_index_python.packages import (
            PackageNotFoundError,
            get_package_share_directory,
        )

        try:
            candidates = [Path(get_package_share_directory(package))]
        except PackageNotFoundError:
            candidates = []
    except ImportError:  # pragma: no cover - ament_index_python ships with rclpy
        candidates = []
    candidates += [share / package for share in _share_directories()]
    for share in candidates:
        for each_kind in kinds:
            path = share / each_kind / f'{name}{_KIND_FILE_SUFFIX[each_kind]}'
            if path.is_file():
                return path
    raise UnknownTypeError(
        f"unknown type '{type_name}': no {'/'.join(kinds)} file for it in any share/{package} "
        'of AMENT_PREFIX_PATH (is the package built, and is env.sh sourced?)'
    )


def interface_text(type_name: str) -> str:
    """Return the definition text of ``type_name`` as installed (comments included)."""
    path = find_interface_file(type_name)
    try:
        return path.read_text(encoding='utf-8')
    except OSError as error:
        raise CliError(f'cannot read {path}: {error}') from error
