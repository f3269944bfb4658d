"""
Message types of a bag: names, rclpy classes, ``ros2msg`` schema texts, type hashes, CDR.

The MCAP file of a rosbag2 recording holds one schema per type, named ``pkg/msg/Type``, in
encoding ``ros2msg``: the installed ``.msg`` text followed by every nested definition
(``MSG: pkg/Type`` blocks); its channels carry the ``RIHS01_...`` type description hash and
messages in CDR, serialised by ``rclpy.serialization`` (imported lazily: reading raw bytes
needs no ROS installation).
"""

import functools
import importlib
import json
import os
from pathlib import Path
import re
import sys

from crane_absorber.errors import MessageTypeError

PROFILE = 'ros2'
"""MCAP profile of a rosbag2 recording."""
SCHEMA_ENCODING = 'ros2msg'
"""Encoding of the schema records."""
MESSAGE_ENCODING = 'cdr'
"""Encoding of the messages (the rosbag2 ``serialization_format``)."""

_TYPE_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')
_PRIMITIVE_TYPES = frozenset((
    'bool', 'byte', 'char', 'float32', 'float64', 'int8', 'uint8', 'int16', 'uint16', 'int32',
    'uint32', 'int64', 'uint64', 'string', 'wstring'))


def normalize_type_name(msg_type):
    """Return ``'pkg/msg/Type'`` for a type name (``pkg/Type`` too) or a message class."""
    if not isinstance(msg_type, str):
        return type_name_of(msg_type)
    match = _TYPE_NAME.match(msg_type)
    if match is None:
        raise MessageTypeError(
            f"message type {msg_type!r} is not of the form 'pkg/msg/Type'")
    return f'{match.group(1)}/msg/{match.group(3)}'


def type_name_of(msg_or_class):
    """Return ``'pkg/msg/Type'`` of a generated rclpy message class or instance."""
    cls = msg_or_class if isinstance(msg_or_class, type) else type(msg_or_class)
    parts = cls.__module__.split('.')
    if len(parts) < 2 or parts[1] != 'msg' or not hasattr(cls, '_TYPE_SUPPORT'):
        raise MessageTypeError(
            f'{cls.__module__}.{cls.__name__} is not a generated ROS 2 message class')
    return f'{parts[0]}/msg/{cls.__name__}'


@functools.lru_cache(maxsize=None)
def message_class(type_name):
    """Import and return the rclpy message class of ``'pkg/msg/Type'``."""
    package, _, name = normalize_type_name(type_name).split('/')
    try:
        module = importlib.import_module(f'{package}.msg')
        return getattr(module, name)
    except (ImportError, AttributeError):
        raise MessageTypeError(
            f"message type {type_name!r} is not installed (no Python module '{package}.msg' "
            f'with class {name!r}); source the ROS workspace that provides it') from None


def interface_search_prefixes(package):
    """Return the install prefixes that may hold ``share/<package>/``, most specific first."""
    prefixes = []
    try:
        from ament_index_python.packages import get_package_share_directory
        prefixes.append(Path(get_package_share_directory(package)).parents[1])
    except (ImportError, LookupError, OSError, ValueError):
        pass  # no ament index in this environment: use the fallbacks below
    try:
        module_file = importlib.import_module(package).__file__
    except ImportError:
        module_file = None
    if module_file:
        # <prefix>/lib/pythonX.Y/site-packages/<package>/__init__.py
        prefixes.append(Path(module_file).resolve().parents[4])
    prefixes.append(Path(sys.prefix))
    for entry in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep):
        if entry:
            prefixes.append(Path(entry))
    return prefixes


@functools.lru_cache(maxsize=None)
def interface_file(package, name, suffix):
    """
    Return the installed ``share/<package>/msg/<name><suffix>`` file, or None.

    ``suffix`` is ``'.msg'`` (the definition) or ``'.json'`` (the type description).
    """
    for prefix in interface_search_prefixes(package):
        candidate = prefix / 'share' / package / 'msg' / f'{name}{suffix}'
        if candidate.is_file():
            return candidate
    return None


def _msg_text(type_name):
    package, _, name = type_name.split('/')
    path = interface_file(package, name, '.msg')
    if path is None:
        raise MessageTypeError(
            f'no definition share/{package}/msg/{name}.msg for {type_name!r} under the ament '
            f'prefixes {[str(p) for p in interface_search_prefixes(package)]}')
    return path.read_text(encoding='utf-8')


def _msg_dependencies(text, package):
    """Nested message types of a ``.msg`` text, as ``pkg/msg/Type``, in field order."""
    found = []
    for line in text.splitlines():
        line = line.split('#', 1)[0].strip()
        if not line:
            continue
        field_type = line.split()[0]
        field_type = re.sub(r'\[[^\]]*\]$', '', field_type)  # arrays: T[], T[3], T[<=3]
        field_type = re.sub(r'<=\d+$', '', field_type)  # bounded strings: string<=10
        if field_type in _PRIMITIVE_TYPES:
            continue
        if '/' not in field_type:
            field_type = ('std_msgs/Header' if field_type == 'Header'
                          and interface_file(package, 'Header', '.msg') is None
                          else f'{package}/{field_type}')
        dependency = normalize_type_name(field_type)
        if dependency not in found:
            found.append(dependency)
    return found


@functools.lru_cache(maxsize=None)
def message_definition(type_name):
    """
    Return the ``ros2msg`` schema text of a type, as rosbag2 writes it.

    The root ``.msg`` comes first; every nested type follows once, depth first, as a line of
    80 ``=``, a line ``MSG: pkg/Type`` and its ``.msg`` text.
    """
    root = normalize_type_name(type_name)
    seen = {root}

    def append(name):
        text = _msg_text(name)
        parts = [text]
        for dependency in _msg_dependencies(text, name.split('/')[0]):
            if dependency in seen:
                continue
            seen.add(dependency)
            package, _, short = dependency.split('/')
            parts.append(f"\n{'=' * 80}\nMSG: {package}/{short}\n")
            parts.append(append(dependency))
        return ''.join(parts)

    return append(root)


@functools.lru_cache(maxsize=None)
def type_description_hash(type_name):
    """
    Return the ``RIHS01_...`` hash of a type, or ``''`` where it is not installed.

    rosidl installs the type description with its hash next to the ``.msg`` file
    (``share/<pkg>/msg/<Type>.json``); it is the hash a publisher reports in
    ``get_publishers_info_by_topic``.
    """
    name = normalize_type_name(type_name)
    package, _, short = name.split('/')
    path = interface_file(package, short, '.json')
    if path is None:
        return ''
    try:
        hashes = json.loads(path.read_text(encoding='utf-8'))['type_hashes']
    except (OSError, ValueError, KeyError, TypeError):
        return ''
    for entry in hashes:
        if isinstance(entry, dict) and entry.get('type_name') == name:
            return str(entry.get('hash_string', ''))
    return ''


@functools.lru_cache(maxsize=None)
def rclpy_serializer():
    """Return ``rclpy.serialization.serialize_message`` (imported on first use)."""
    from rclpy.serialization import serialize_message
    return serialize_message


def serializer():
    """Return the serialiser of the bags, :func:`serialize` (rclpy imported on first use)."""
    rclpy_serializer()
    return serialize


def serialize(message):
    """
    Return the CDR bytes of an rclpy message (rclpy's own serializer), cut to their length.

    ``rclpy.serialization`` with Fast DDS returns the buffer of its size estimate, which
    counts alignment for empty sequences of 8-byte numbers that the data does not have:
    a ``rcl_interfaces/msg/ParameterEvent`` comes out 8 bytes per parameter too long, the
    tail uninitialised. Readers that check the length (rosbags) refuse such a message, and
    what rosbag2 records from the wire has no tail; so for types with such sequences the
    bytes are cut to the length their fields take (:func:`cdr_length`).
    """
    data = rclpy_serializer()(message)
    if _has_wide_sequences(type(message)):
        length = cdr_length(message)
        if length is not None and length < len(data):
            return data[:length]
    return data


_WIDE = 8
"""Element size, bytes, of the sequences whose alignment the size estimate counts when empty."""
_BASIC_SIZES = {
    'boolean': 1, 'octet': 1, 'char': 1, 'uint8': 1, 'int8': 1, 'uint16': 2, 'int16': 2,
    'wchar': 2, 'uint32': 4, 'int32': 4, 'float': 4, 'uint64': 8, 'int64': 8, 'double': 8,
    'long double': 16}


def _fields(cls):
    return zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES)


def _nested_class(slot):
    module = importlib.import_module('.'.join(slot.namespaces))
    return getattr(module, slot.name)


@functools.lru_cache(maxsize=None)
def _has_wide_sequences(cls):
    """Return True if a message class holds (at any depth) a sequence of 8-byte numbers."""
    from rosidl_parser import definition
    if not hasattr(cls, 'SLOT_TYPES'):
        return False
    for _, slot in _fields(cls):
        element = slot.value_type if isinstance(slot, definition.AbstractNestedType) else slot
        if isinstance(slot, definition.AbstractSequence) and \
                isinstance(element, definition.BasicType) and \
                _BASIC_SIZES.get(element.typename) == _WIDE:
            return True
        if isinstance(element, definition.NamespacedType) and \
                _has_wide_sequences(_nested_class(element)):
            return True
    return False


def cdr_length(message):
    """
    Return the length of a message's CDR bytes (4-byte encapsulation header included).

    Plain CDR: every number aligned to its size from the start of the data, strings and
    sequences with a 4-byte length first. None for what this does not measure (wide strings).
    """
    end = _struct_end(message, 0)
    return None if end is None else 4 + end


def _aligned(offset, size):
    return offset + (-offset % size)


def _struct_end(message, offset):
    for name, slot in _fields(type(message)):
        offset = _field_end(slot, getattr(message, name), offset)
        if offset is None:
            return None
    return offset


def _field_end(slot, value, offset):
    from rosidl_parser import definition
    if isinstance(slot, definition.AbstractNestedType):
        if isinstance(slot, definition.Array):
            count = slot.size
        else:
            offset = _aligned(offset, 4) + 4
            count = len(value)
        element = slot.value_type
        if count and isinstance(element, definition.BasicType):
            size = _BASIC_SIZES[element.typename]
            return _aligned(offset, size) + size * count
        for item in value:
            offset = _field_end(element, item, offset)
            if offset is None:
                return None
        return offset
    if isinstance(slot, definition.BasicType):
        size = _BASIC_SIZES[slot.typename]
        return _aligned(offset, size) + size
    if isinstance(slot, definition.AbstractWString):
        return None
    if isinstance(slot, definition.AbstractString):
        return _aligned(offset, 4) + 4 + len(value.encode('utf-8')) + 1
    return _struct_end(value, offset)
