"""YAML <-> ROS 2 messages through each message's own introspection.

``SLOT_TYPES`` and ``get_fields_and_field_types()`` of the generated class say what every field
is; nested messages, sequences, arrays, strings, bytes and ``builtin_interfaces`` times are filled
and printed from that, with errors that name the field and the type.
"""

from __future__ import annotations

import array
import math
import sys
import time
from typing import Any

import yaml
from rosidl_parser import definition

from ros2_cli.errors import MessageYamlError
from ros2_cli.interfaces import get_message_class, type_name_of

__all__ = [
    'fill_message',
    'message_to_ordered_dict',
    'dump_yaml',
    'message_to_yaml',
    'parse_yaml_values',
    'plain_value',
    'yaml_to_message',
]

_FLOAT_TYPES = {'float', 'double', 'long double'}
_INTEGER_RANGES = {
    'int8': (-2**7, 2**7 - 1), 'uint8': (0, 2**8 - 1), 'char': (0, 2**8 - 1),
    'int16': (-2**15, 2**15 - 1), 'uint16': (0, 2**16 - 1),
    'int32': (-2**31, 2**31 - 1), 'uint32': (0, 2**32 - 1),
    'int64': (-2**63, 2**63 - 1), 'uint64': (0, 2**64 - 1),
}
_TIME_TYPES = {'builtin_interfaces/msg/Time', 'builtin_interfaces/msg/Duration'}


def _where(path: str) -> str:
    return f" (at '{path}')" if path else ''


def _describe(value: Any) -> str:
    text = repr(value)
    if len(text) > 60:
        text = text[:57] + '...'
    return f'{type(value).__name__} {text}'


def parse_yaml_values(text: str | None) -> dict[str, Any]:
    """Parse the YAML of a command line (``"{data: 'x'}"``) into a mapping; empty means ``{}``."""
    if text is None or not text.strip():
        return {}
    try:
        values = yaml.safe_load(text)
    except yaml.YAMLError as error:
        raise MessageYamlError(f'the values are not valid YAML: {error}; '
                               "write them as a YAML mapping, e.g. \"{data: 'hello'}\"") from error
    if values is None:
        return {}
    if not isinstance(values, dict):
        raise MessageYamlError(
            'the values must be a YAML mapping of field names to values, '
            f'got {_describe(values)}; write them as e.g. "{{data: \'hello\'}}"'
        )
    return values


def _namespaced_name(slot_type: definition.NamespacedType) -> str:
    return '/'.join(slot_type.namespaces + [slot_type.name])


def _class_of(slot_type: definition.NamespacedType) -> Any:
    return get_message_class(_namespaced_name(slot_type))


def _convert_basic(typename: str, value: Any, path: str, owner: str) -> Any:
    where = f"field '{path}' of {owner}"
    if typename == 'boolean':
        if isinstance(value, bool):
            return value
        if isinstance(value, int) and value in (0, 1):
            return bool(value)
        raise MessageYamlError(f'{where} is a boolean; got {_describe(value)} (use true or false)')
    if typename in _FLOAT_TYPES:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            if isinstance(value, str) and value.strip().lower() in ('nan', 'inf', '-inf', '.nan',
                                                                    '.inf', '-.inf'):
                return float(value.strip().lstrip('.').replace('-.', '-'))
            raise MessageYamlError(f'{where} is a {typename}; got {_describe(value)}')
        return float(value)
    if typename == 'octet':
        if isinstance(value, (bytes, bytearray)) and len(value) == 1:
            return bytes(value)
        if isinstance(value, int) and not isinstance(value, bool) and 0 <= value <= 255:
            return bytes([value])
        raise MessageYamlError(f'{where} is a byte; got {_describe(value)} (use 0..255)')
    if typename in _INTEGER_RANGES:
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        if isinstance(value, str) and typename == 'char' and len(value) == 1:
            value = ord(value)
        if isinstance(value, bool) or not isinstance(value, int):
            raise MessageYamlError(f'{where} is an {typename}; got {_describe(value)}')
        low, high = _INTEGER_RANGES[typename]
        if not low <= value <= high:
            raise MessageYamlError(f'{where} is an {typename} ({low}..{high}); got {value}')
        return value
    raise MessageYamlError(f'{where} has type {typename}, which this tool cannot fill')


def _convert_string(slot_type: Any, value: Any, path: str, owner: str) -> str:
    if isinstance(value, bool) or isinstance(value, (dict, list)) or value is None:
        raise MessageYamlError(f"field '{path}' of {owner} is a string; got {_describe(value)} "
                               "(quote it: 'text')")
    if not isinstance(value, str):
        value = str(value)
    if '\0' in value:
        raise MessageYamlError(
            f"field '{path}' of {owner} holds a NUL character (\\0) at position "
            f"{value.index(chr(0))}; a ROS 2 string ends at its first NUL, so the rest would be "
            'cut off on the way: remove it')
    maximum = getattr(slot_type, 'maximum_size', None)
    if isinstance(maximum, int) and len(value) > maximum:
        raise MessageYamlError(f"field '{path}' of {owner} holds at most {maximum} characters; "
                               f'got {len(value)}')
    return value


def _convert_element(slot_type: Any, value: Any, path: str, owner: str) -> Any:
    if isinstance(slot_type, definition.NamespacedType):
        return _build_message(_class_of(slot_type), value, path)
    if isinstance(slot_type, definition.AbstractGenericString):
        return _convert_string(slot_type, value, path, owner)
    if isinstance(slot_type, definition.BasicType):
        return _convert_basic(slot_type.typename, value, path, owner)
    raise MessageYamlError(f"field '{path}' of {owner} has a type this tool cannot fill")


def _convert_sequence(slot_type: Any, value: Any, path: str, owner: str) -> Any:
    element_type = slot_type.value_type
    is_byte_like = (isinstance(element_type, definition.BasicType)
                    and element_type.typename in ('uint8', 'octet', 'char'))
    if isinstance(value, (bytes, bytearray)) and is_byte_like:
        items: list[Any] = list(value)
    elif isinstance(value, str) and is_byte_like:
        items = list(value.encode('utf-8'))
    elif isinstance(value, (list, tuple)):
        items = list(value)
    else:
        raise MessageYamlError(f"field '{path}' of {owner} is a sequence; got {_describe(value)} "
                               '(use a YAML list: [1, 2])')
    if isinstance(slot_type, definition.Array) and len(items) != slot_type.size:
        raise MessageYamlError(f"field '{path}' of {owner} is an array of exactly "
                               f'{slot_type.size} elements; got {len(items)}')
    if isinstance(slot_type, definition.BoundedSequence) and len(items) > slot_type.maximum_size:
        raise MessageYamlError(f"field '{path}' of {owner} holds at most "
                               f'{slot_type.maximum_size} elements; got {len(items)}')
    converted = [_convert_element(element_type, item, f'{path}[{index}]', owner)
                 for index, item in enumerate(items)]
    if is_byte_like and element_type.typename != 'octet':
        return array.array('B', converted)
    return converted


def _time_from_value(message_class: Any, value: Any, path: str) -> Any | None:
    type_name = type_name_of(message_class)
    if type_name not in _TIME_TYPES:
        return None
    if type_name.endswith('/Time') and isinstance(value, str) and value.strip() == 'now':
        nanoseconds = time.time_ns()
    elif isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value):
        nanoseconds = int(round(value * 1e9))
    else:
        return None
    message = message_class()
    message.sec, message.nanosec = divmod(nanoseconds, 1_000_000_000)
    return message


def _build_message(message_class: Any, value: Any, path: str) -> Any:
    timed = _time_from_value(message_class, value, path)
    if timed is not None:
        return timed
    if type_name_of(message_class) == 'std_msgs/msg/Header' and value == 'auto':
        message = message_class()
        message.stamp = _time_from_value(type(message.stamp), 'now', path)
        return message
    if value is None:
        value = {}
    if not isinstance(value, dict):
        raise MessageYamlError(
            f'{type_name_of(message_class)}{_where(path)} is a message; '
            f'got {_describe(value)} (use a YAML mapping of its fields)'
        )
    message = message_class()
    fill_message(message, value, path)
    return message


def fill_message(message: Any, values: dict[str, Any], path: str = '') -> Any:
    """Set the fields of ``message`` from ``values`` (a mapping, possibly nested); return it."""
    message_class = type(message)
    owner = type_name_of(message_class)
    field_names = list(message_class.get_fields_and_field_types())
    slot_types = dict(zip(field_names, message_class.SLOT_TYPES, strict=True))
    for name, value in values.items():
        field_path = f'{path}.{name}' if path else str(name)
        if name not in slot_types:
            fields_text = ', '.join(field_names) if field_names else '(none)'
            raise MessageYamlError(f"unknown field '{name}' in {owner}{_where(path)}; "
                                   f'fields are: {fields_text}')
        slot_type = slot_types[name]
        if isinstance(slot_type, definition.AbstractNestedType):
            converted = _convert_sequence(slot_type, value, field_path, owner)
        else:
            converted = _convert_element(slot_type, value, field_path, owner)
        try:
            setattr(message, name, converted)
        except (AssertionError, TypeError, ValueError) as error:
            raise MessageYamlError(f"field '{field_path}' of {owner} rejects "
                                   f'{_describe(value)}: {error}') from error
    return message


def yaml_to_message(message_class: Any, text: str | dict[str, Any] | None) -> Any:
    """Build a ``message_class`` message from YAML text (or an already parsed mapping)."""
    values = text if isinstance(text, dict) else parse_yaml_values(text)
    return _build_message(message_class, values, '')


def plain_value(value: Any, truncate_length: int | None = None, no_arr: bool = False,
                no_str: bool = False) -> Any:
    """Return a field value as plain YAML-able data (messages as dicts, arrays as lists)."""
    if hasattr(value, 'get_fields_and_field_types'):
        return message_to_ordered_dict(value, truncate_length, no_arr, no_str)
    if isinstance(value, (bytes, bytearray)):
        if len(value) == 1:
            return value[0]
        return list(value)
    if isinstance(value, str):
        if no_str:
            return f'<string length: <{len(value)}>>'
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + '...'
        return value
    if isinstance(value, (list, tuple, array.array)) or type(value).__name__ == 'ndarray':
        items = value.tolist() if hasattr(value, 'tolist') else list(value)
        if no_arr:
            return (f'<sequence type: {_sequence_element_name(items)}, '
                    f'length: {len(items)}>')
        truncated = truncate_length is not None and len(items) > truncate_length
        if truncated:
            items = items[:truncate_length]
        plain = [plain_value(item, truncate_length, no_arr, no_str) for item in items]
        if truncated:
            plain.append('...')
        return plain
    if hasattr(value, 'item') and not isinstance(value, (int, float, bool)):
        return value.item()  # a numpy scalar
    return value


def _sequence_element_name(items: list[Any]) -> str:
    if not items:
        return 'unknown'
    return type(items[0]).__name__


def message_to_ordered_dict(message: Any, truncate_length: int | None = None,
                            no_arr: bool = False, no_str: bool = False) -> dict[str, Any]:
    """Return the fields of ``message`` as a plain nested ``dict`` (field order kept)."""
    return {
        name: plain_value(getattr(message, name), truncate_length, no_arr, no_str)
        for name in type(message).get_fields_and_field_types()
    }


class _OrderedDumper(yaml.SafeDumper):
    """A YAML dumper that keeps field order and never emits aliases."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


def dump_yaml(data: Any, flow_style: bool = False) -> str:
    """Dump plain data as YAML the way ``ros2 topic echo`` shows it."""
    return yaml.dump(data, Dumper=_OrderedDumper, default_flow_style=flow_style,
                     allow_unicode=True, sort_keys=False, width=sys.maxsize)


def message_to_yaml(message: Any, truncate_length: int | None = None, no_arr: bool = False,
                    no_str: bool = False, flow_style: bool = False) -> str:
    """Return ``message`` as YAML text (ends with a newline), like ros2cli prints it."""
    return dump_yaml(message_to_ordered_dict(message, truncate_length, no_arr, no_str),
                     flow_style)
