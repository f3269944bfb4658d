"""
The parameter overrides of a ``sim`` start, read and checked before ROS sees them.

rcl and rclpy accept overrides that a node never uses without a word: a name the node does not
declare (a typo, a parameter of another absorber kind), a value of the wrong type (rcl keeps
the earlier value), a parameters file whose node key does not match the node. ``sim`` reads
the same arguments first -- ``-p NAME:=VALUE`` and ``--params-file PATH`` after ``--ros-args``,
in order, after the ``--config`` file -- with rcl's rules for values and node keys, and stops
the start on every override that would not apply (:func:`check`), naming the parameter, the
value and where it came from (:class:`Override`). A ``ros2 param dump`` of the node applies as
it is: its read-only views of the node's state (``tuning.active.*``, :func:`is_view`) are
skipped and rclpy's own parameters (``use_sim_time``, ``start_type_description_service``)
accepted.

ROS-free apart from the ROS argument syntax: no rclpy import.
"""

from collections import namedtuple
import math
import re

from crane_absorber import cases
from crane_absorber.errors import (
    ConfigError, cut, ECHO_LIMIT, OverrideError, ParameterError, shown,
)
from crane_absorber.live import settings as table
import yaml

NODE_NAME = 'crane_absorber'

PATH_LIMIT = 4 * ECHO_LIMIT
"""Longest echo of a file path, in characters: a real path stays whole, a hostile one is cut."""

RCL_PARAMETERS = {'use_sim_time': bool, 'start_type_description_service': bool}
"""Parameters that rclpy declares on every node, with their types."""

READ_ONLY_VIEWS = ('tuning.active.',)
"""Prefixes of the read-only parameters that show the node's state (``tuning.active.*``).

The node sets them itself: a ``ros2 param dump`` of the node carries them, and a start from
that dump skips them (the node logs one INFO line naming them) instead of refusing it."""

_VALUE_OPTIONS = ('-r', '--remap', '-p', '--param', '--params-file', '--log-level',
                  '--log-file-name', '-e', '--enclave', '--log-config-file')
_TRUE = ('Y', 'y', 'yes', 'Yes', 'YES', 'true', 'True', 'TRUE', 'on', 'On', 'ON')
_FALSE = ('N', 'n', 'no', 'No', 'NO', 'false', 'False', 'FALSE', 'off', 'Off', 'OFF')
_ROS_TYPE = {bool: 'BOOL', int: 'INTEGER', float: 'DOUBLE', str: 'STRING'}
_EXPECTED = {float: 'DOUBLE, e.g. 5.0 not 5', bool: 'BOOL', str: 'STRING',
             int: 'INTEGER, e.g. 8765 not 8765.0'}


def is_view(name):
    """Return True if ``name`` is a read-only view of the node's state (``tuning.active.*``)."""
    return str(name).startswith(READ_ONLY_VIEWS)


def shown_path(path):
    """Return a file path quoted for a message, bounded to :data:`PATH_LIMIT` characters."""
    return shown(str(path), PATH_LIMIT)


class Override(namedtuple('Override', 'name value ros_type source')):
    """
    One parameter value given at start-up.

    ``value`` as rcl reads it, ``ros_type`` its ROS type name (``DOUBLE``, ``STRING``,
    ``DOUBLE_ARRAY``, ...), ``source`` where it comes from, for a message (``the command line
    (-p payload.mass:=abc)``, ``parameters file ./x.yaml``, ``config .../default.yaml``).
    """


class RosArguments(namedtuple('RosArguments', 'params namespace node_name')):
    """
    What the ROS arguments of a start say about parameters.

    ``params``: ``('param', text)`` for ``-p text`` and ``('file', path)`` for
    ``--params-file path``, in order; ``namespace`` and ``node_name``: after the remappings.
    """

    @property
    def files(self):
        """Return the paths of the ``--params-file`` arguments, in order."""
        return [value for kind, value in self.params if kind == 'file']

    @property
    def fully_qualified_name(self):
        """Return the node's fully qualified name, e.g. ``/crane5/crane_absorber``."""
        return (self.namespace.rstrip('/') or '') + '/' + self.node_name


def parse_ros_arguments(argv):
    """
    Return the :class:`RosArguments` of ``argv`` (the tokens after the tool's own options).

    Parameters
    ----------
    argv : list of str
        Command-line tokens; only those inside ``--ros-args ... [--]`` are ROS arguments.

    """
    params, namespace, node_name = [], '/', NODE_NAME
    inside, tokens = False, list(argv)
    index = 0
    while index < len(tokens):
        token = tokens[index]
        index += 1
        if token == '--ros-args':
            inside = True
            continue
        if not inside:
            continue
        if token == '--':
            inside = False
            continue
        if token not in _VALUE_OPTIONS or index >= len(tokens):
            continue
        value = tokens[index]
        index += 1
        if token in ('-p', '--param'):
            params.append(('param', value))
        elif token == '--params-file':
            params.append(('file', value))
        elif token in ('-r', '--remap'):
            namespace, node_name = _remap(value, namespace, node_name)
    return RosArguments(params, namespace, node_name)


def _remap(rule, namespace, node_name):
    """Apply a ``[node:]__ns:=X`` or ``[node:]__node:=X`` rule; return (namespace, name)."""
    target, _, replacement = rule.partition(':=')
    prefix, _, key = target.rpartition(':')
    if prefix and prefix != NODE_NAME:
        return namespace, node_name
    if key == '__ns':
        namespace = replacement if replacement.startswith('/') else '/' + replacement
    elif key in ('__node', '__name'):
        node_name = replacement
    return namespace, node_name


def node_key_matches(key, fully_qualified_name):
    """
    Return True if a parameters file's node key applies to the node, by rcl's rules.

    A key without a leading ``/`` is taken from the root; ``*`` matches one name token (or
    part of one), ``**`` any number of tokens.

    Parameters
    ----------
    key : str
        The top-level key of a parameters file, e.g. ``/**``, ``crane_absorber``.
    fully_qualified_name : str
        The node's name with its namespace, e.g. ``/crane5/crane_absorber``.

    """
    key = str(key)
    if not key.startswith('/'):
        key = '/' + key
    pattern = ''
    for token in key.strip('/').split('/'):
        if token == '**':
            pattern += '(/[^/]+)*'
        else:
            pattern += '/' + '[^/]*'.join(re.escape(part) for part in token.split('*'))
    return re.fullmatch(pattern, fully_qualified_name) is not None


def _scalar(node):
    """Return the value of a YAML scalar node as rcl reads it (unquoted: bool, int, float)."""
    text = node.value
    if node.style in ("'", '"'):
        return text
    if text in _TRUE:
        return True
    if text in _FALSE:
        return False
    try:
        return int(text, 10)
    except ValueError:
        pass
    special = {'.nan': math.nan, '.NaN': math.nan, '.NAN': math.nan, '.inf': math.inf,
               '.Inf': math.inf, '.INF': math.inf, '-.inf': -math.inf, '-.Inf': -math.inf,
               '-.INF': -math.inf}
    if text in special:
        return special[text]
    try:
        return float(text)
    except ValueError:
        return text


def _value(node):
    """Return a YAML node's value: a scalar by :func:`_scalar`, a list, or a dict."""
    if isinstance(node, yaml.ScalarNode):
        return _scalar(node)
    if isinstance(node, yaml.SequenceNode):
        return [_value(item) for item in node.value]
    return {str(_value(k)): _value(v) for k, v in node.value}


def ros_type(value):
    """Return the ROS type name of a value as rcl reads it (``DOUBLE``, ``STRING_ARRAY``)."""
    if isinstance(value, list):
        inner = {ros_type(item) for item in value} or {'DOUBLE'}
        return (inner.pop() if len(inner) == 1 else 'MIXED') + '_ARRAY'
    return _ROS_TYPE.get(type(value), type(value).__name__)


def _flatten(tree, prefix=''):
    flat = {}
    for key, value in tree.items():
        if isinstance(value, dict):
            flat.update(_flatten(value, f'{prefix}{key}.'))
        else:
            flat[f'{prefix}{key}'] = value
    return flat


def _bare(text):
    """Return ``text`` as its ``repr`` without the quotes, bounded (:func:`errors.cut`)."""
    return cut(repr(text)[1:-1], size=len(text))


def parse_param_argument(text):
    """
    Return ``(name, value)`` of a ``-p NAME:=VALUE`` argument, or raise :class:`OverrideError`.

    Parameters
    ----------
    text : str
        The argument after ``-p``.

    """
    name, sep, raw = text.partition(':=')
    if not sep or not name:
        raise OverrideError(f'parameter {shown(text)}: expected NAME:=VALUE after -p')
    if raw.strip() == '':
        raise OverrideError(
            f"parameter {cut(name)}: no value after ':=' on the command line (-p "
            f'{_bare(text)}); an empty string is written {cut(name)}:="\'\'"')
    try:
        node = yaml.compose(raw)
    except yaml.YAMLError as exc:
        raise OverrideError(f'parameter {cut(name)}: cannot read the value {shown(raw)}: '
                            f'{cut(str(exc).splitlines()[0], 200)}') from None
    return name, _value(node)


def read_params_file(path, fully_qualified_name):
    """
    Return ``{name: value}`` of a parameters file's sections that apply to the node.

    Raises :class:`ConfigError` for a file that cannot be read, or that has no section for the
    node (its keys are named).

    Parameters
    ----------
    path : str
        The ``--params-file`` argument.
    fully_qualified_name : str
        The node's name with its namespace.

    """
    try:
        with open(path) as stream:
            document = yaml.compose(stream)
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'cannot read parameters file {shown_path(path)}: '
                          f'{cut(" ".join(str(exc).split()), 300)}') from None
    tree = _value(document) if document is not None else {}
    if not isinstance(tree, dict):
        raise ConfigError(f"parameters file {shown_path(path)}: expected a mapping 'NODE: "
                          "ros__parameters: {...}'")
    matching = [k for k in tree if node_key_matches(k, fully_qualified_name)]
    if not matching:
        keys = ', '.join(shown(k) for k in list(tree)[:10]) or 'none'
        if len(tree) > 10:
            keys += f' and {len(tree) - 10} more'
        raise ConfigError(
            f'parameters file {shown_path(path)} has no section for the node '
            f'{cut(fully_qualified_name)} '
            f"(its keys: {keys}); key it '/**' to apply it in any namespace")
    values = {}
    for key in matching:
        section = tree[key]
        params = section.get('ros__parameters') if isinstance(section, dict) else None
        if not isinstance(params, dict):
            raise ConfigError(f'parameters file {shown_path(path)}: section {shown(key)} has no '
                              "'ros__parameters' mapping")
        values.update(_flatten(params))
    return values


def collect(config_path, config_params, ros_argv):
    """
    Return ``(overrides, arguments)``: every start-up value with its source, last one wins.

    Parameters
    ----------
    config_path : str or pathlib.Path
        The ``--config`` file (for the source of its values).
    config_params : dict
        Its parameters, flat (``payload.mass``).
    ros_argv : list of str
        The ROS arguments (``--ros-args ...``).

    """
    arguments = parse_ros_arguments(ros_argv)
    overrides = {}
    for name, value in config_params.items():
        overrides[name] = Override(name, value, ros_type(value), _config_source(config_path))
    for kind, text in arguments.params:
        if kind == 'param':
            name, value = parse_param_argument(text)
            node, colon, bare = name.rpartition(':')
            if colon and node != arguments.node_name:
                raise OverrideError(f'parameter {cut(name)}: for the node {shown(node)}; this '
                                    f'node is {shown(arguments.node_name)} (write -p '
                                    f'{cut(bare)}:=...)')
            found = {bare if colon else name: value}
            source = f'the command line (-p {_bare(text)})'
        else:
            found = read_params_file(text, arguments.fully_qualified_name)
            source = f'parameters file {cut(text, PATH_LIMIT)}'
        for name, value in found.items():
            overrides[name] = Override(name, value, ros_type(value), source)
    return overrides, arguments


def views(names):
    """Return, sorted, those of the given names that :func:`is_view` takes for read-only views."""
    return sorted(name for name in names if is_view(name))


def kind_of(overrides):
    """Return the absorber kind the overrides start (the default when none is given)."""
    given = overrides.get('absorber.kind')
    return table.SETTINGS_BY_NAME['absorber.kind'].default if given is None else given.value


def from_config_only(overrides, config_path):
    """Return the names whose value comes from the ``--config`` file (not from the user)."""
    return {o.name for o in overrides.values() if o.source == _config_source(config_path)}


def _config_source(config_path):
    """Return the source of the values of the ``--config`` file, for a message."""
    return f'config {cut(config_path, PATH_LIMIT)}'


def check(overrides):
    """
    Raise :class:`OverrideError` for the first override that would not apply.

    An override applies when its name is a parameter of the node for the absorber kind it
    starts (or one rclpy declares, like ``use_sim_time``) and its value has the parameter's
    type and lies in its range. A read-only view of the node's state (``tuning.active.*``,
    :func:`is_view`: in a ``ros2 param dump`` of the node) is skipped, whatever its value.

    Parameters
    ----------
    overrides : dict
        ``{name: Override}`` (see :func:`collect`).

    """
    kind_override = overrides.get('absorber.kind')
    if kind_override is not None:
        _check_one(table.SETTINGS_BY_NAME['absorber.kind'], kind_override)
    kind = kind_of(overrides)
    known = {s.name: s for s in table.settings_for_kind(kind)}
    for name, override in overrides.items():
        if is_view(name):
            continue
        if name in RCL_PARAMETERS:
            wanted = RCL_PARAMETERS[name]
            if type(override.value) is not wanted:
                raise OverrideError(
                    f'parameter {name}: {shown(override.value)} ({override.ros_type}) is not '
                    f'allowed: expected true or false ({_EXPECTED[wanted]}); from '
                    f'{override.source}')
            continue
        spec = known.get(name)
        if spec is None:
            raise OverrideError(f'parameter {cut(name)}: {_unknown(name, kind)}; from '
                                f'{override.source}')
        _check_one(spec, override)


def _unknown(name, kind):
    """Return why ``name`` is no parameter of the node for ``kind``."""
    if name in table.SETTINGS_BY_NAME:
        owners = table.SETTINGS_BY_NAME[name].kinds or cases.KINDS
        return (f'absorber.kind {kind!r} has no such parameter (it belongs to '
                f'{", ".join(owners)})')
    close = _closest(name, [s.name for s in table.settings_for_kind(kind)])
    hint = f'; did you mean {close}?' if close else ''
    return f'not a parameter of this node (absorber.kind {kind!r}){hint}'


def _closest(name, names):
    import difflib
    found = difflib.get_close_matches(name, names, n=1, cutoff=0.75)
    return found[0] if found else None


def _check_one(spec, override):
    """Raise :class:`OverrideError` unless the override has the type and range of ``spec``."""
    value = override.value
    if type(value) is not spec.value_type:
        raise OverrideError(
            f'parameter {spec.name}: {shown(value)} ({override.ros_type}) is not allowed: '
            f'expected {spec.allowed()} ({_EXPECTED[spec.value_type]}); from '
            f'{override.source}')
    try:
        table.check_value(spec.name, value)
    except ParameterError as exc:
        raise OverrideError(f'parameter {spec.name}: {exc}; from {override.source}') from None


__all__ = ['OverrideError', 'Override', 'RCL_PARAMETERS', 'READ_ONLY_VIEWS', 'check', 'collect',
           'from_config_only', 'is_view', 'kind_of', 'node_key_matches', 'parse_param_argument',
           'parse_ros_arguments', 'read_params_file', 'ros_type', 'views']
