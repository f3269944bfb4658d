"""
A parameter dump of a running node in the layout of ``ros2 param dump``, for the tests.

``ros2 param dump /NODE`` (ros2param, Jazzy) lists the node's parameter names through its
``list_parameters`` service, reads their values in one ``get_parameters`` call, nests each
dotted name into dicts at every ``.`` (``tuning.active.arm_length`` becomes
``tuning: {active: {arm_length: ...}}``) under ``{FULL_NODE_NAME: {'ros__parameters': ...}}``,
and writes it with ``yaml.dump(..., default_flow_style=False)`` (keys sorted). The ros2 CLI is
not a dependency of the package, so the tests rebuild that output here from the same service
calls.
"""

from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import GetParameters, ListParameters
import yaml

_FIELDS = {
    ParameterType.PARAMETER_BOOL: 'bool_value',
    ParameterType.PARAMETER_INTEGER: 'integer_value',
    ParameterType.PARAMETER_DOUBLE: 'double_value',
    ParameterType.PARAMETER_STRING: 'string_value',
    ParameterType.PARAMETER_BYTE_ARRAY: 'byte_array_value',
    ParameterType.PARAMETER_BOOL_ARRAY: 'bool_array_value',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'integer_array_value',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'double_array_value',
    ParameterType.PARAMETER_STRING_ARRAY: 'string_array_value',
}


def python_value(value):
    """Return a ``rcl_interfaces/ParameterValue`` as the Python value the dump writes."""
    if value.type == ParameterType.PARAMETER_NOT_SET:
        return None
    field = getattr(value, _FIELDS[value.type])
    return list(field) if value.type >= ParameterType.PARAMETER_BYTE_ARRAY else field


def nest(tree, name, value):
    """Put ``value`` into ``tree`` under ``name``, one dict level per ``.`` of the name."""
    head, dot, rest = name.partition('.')
    if dot:
        nest(tree.setdefault(head, {}), rest, value)
    else:
        tree[name] = value


def dump(call, node_name):
    """
    Return the ``ros2 param dump`` text of a node.

    Parameters
    ----------
    call : callable
        ``call(srv_type, service_name, request)`` returning the response (a probe's ``call``).
    node_name : str
        The node's fully qualified name, e.g. ``/crane_absorber``.

    """
    listed = call(ListParameters, f'{node_name}/list_parameters', ListParameters.Request())
    names = sorted(listed.result.names)
    got = call(GetParameters, f'{node_name}/get_parameters', GetParameters.Request(names=names))
    parameters = {}
    for name, value in zip(names, got.values):
        nest(parameters, name, python_value(value))
    return yaml.dump({node_name: {'ros__parameters': parameters}}, default_flow_style=False)
