"""
docs/ros_interface.md's tables against running nodes: neither lists what the other lacks.

Nodes of every absorber kind (planar), and a spatial one, run in-process on ROS domain 31
(localhost only), each in its own namespace; their topics, services and parameters are read
from the ROS graph and the parameter services, as ``ros2 topic list``, ``ros2 service list`` and
``ros2 param describe`` read them:

* published and subscribed topics: name, type, reliability and durability of the QoS column;
  a row that says ``only with `NAME: true``` is expected only on a node started with it;
* services: name and type; rclpy's standard parameter services must be named in the
  Services section;
* parameters (the Parameters table, the ``tuning.active.*`` table and rclpy's): name, type,
  range or choices, unit, read-only flag, the kinds that have them, and the default on a node
  of the kind started with nothing else;
* docs/bags.md's table of recorded topics against the topics of a real recording (domain 32);
* the Diagnostics table: every status the node reports (named ``<node>: <status>``) with its
  keys, while recording and after (domain 32 too: each of the two closes its node before it
  ends); a key written with ``<...>`` is a pattern.
"""

import collections
import math
import os
from pathlib import Path
import re

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
rclpy = pytest.importorskip('rclpy')

# After the skip (every module below needs ROS), in one alphabetical third-party group.
from crane_absorber import cases  # noqa: E402, I100
import doc_tables  # noqa: E402 (test helper module)
from node_harness import Ros  # noqa: E402 (test helper module)
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import DescribeParameters, ListParameters  # noqa: E402
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
DOC = REPO / 'docs' / 'ros_interface.md'
DOMAIN = 31
STANDARD_TOPICS = ('/rosout', '/parameter_events')
STANDARD_SERVICE_TYPES = ('rcl_interfaces/srv/', 'type_description_interfaces/srv/')
_TYPES = {'true/false': ParameterType.PARAMETER_BOOL, 'string': ParameterType.PARAMETER_STRING}
_CONDITION = re.compile(r'only with `([\w.]+): true`')

NODES = {                           # namespace: parameters of the start
    'tri': {},                      # the default config: tri_pendulum, planar
    'none': {'absorber.kind': 'none'},
    'cable': {'absorber.kind': 'cable', 'estimator.enabled': True},
    'below': {'absorber.kind': 'below', 'use_sim_time': True},
    'spatial': {'model.spatial': True, 'publish_clock': True},
}


def doc_tables_by(first_header, section):
    """Return the rows of the tables in ``section`` whose first header is ``first_header``."""
    rows = []
    for table in doc_tables.tables(DOC.read_text()):
        if table.header[0] == first_header and any(section in h for h in table.headings):
            rows.extend(table.rows)
    return rows


def section_text(title):
    """Return the text of the ``## title`` section of the doc."""
    text = DOC.read_text()
    start = text.index(f'\n## {title}\n')
    end = text.find('\n## ', start + 1)
    return text[start:end if end > 0 else len(text)]


def row_name(row, column):
    names = doc_tables.code_names(row[column])
    assert len(names) == 1, f'row without one `name` in column {column!r}: {row}'
    return names[0]


def condition(row):
    """Return the parameter a row is conditional on (``only with `NAME: true```), or None."""
    found = _CONDITION.findall(' '.join(row.values()))
    return found[0] if found else None


def ros_type(text):
    """Return the ROS type name of a doc's ``pkg/Type`` with the interface kind put in."""
    package, _, name = text.strip('`').partition('/')
    return package, name


def graph_name(name, namespace):
    return name if name.startswith('/') else f'/{namespace}/{name}'


@pytest.fixture(scope='module')
def nodes():
    """Start each node of :data:`NODES`, read its graph and parameters; yield them by name."""
    ros = Ros(DOMAIN)
    found = {}
    try:
        for namespace, values in NODES.items():
            node = ros.start(namespace=namespace, **values)
            assert ros.spin_until(lambda: in_graph(ros.probe, namespace)), namespace
            found[namespace] = read_node(ros, node, namespace, values)
            ros.executor.remove_node(node)
            node.destroy_node()
            ros.nodes.remove(node)
        yield found
    finally:
        ros.close()


def in_graph(probe, namespace):
    """Return True once the graph shows the node's publishers, subscriptions and services."""
    where = ('crane_absorber', f'/{namespace}')
    return (f'/{namespace}/joint_states' in dict(
        probe.get_publisher_names_and_types_by_node(*where))
        and f'/{namespace}/hoist_length' in dict(
            probe.get_subscriber_names_and_types_by_node(*where))
        and f'/{namespace}/reset' in dict(probe.get_service_names_and_types_by_node(*where)))


def read_node(ros, node, namespace, values):
    probe = ros.probe
    full = f'/{namespace}/crane_absorber'
    listed = ros.call(ListParameters, f'{full}/list_parameters', ListParameters.Request())
    names = sorted(listed.result.names)
    described = ros.call(DescribeParameters, f'{full}/describe_parameters',
                         DescribeParameters.Request(names=names))
    info = {'values': values, 'kind': node.sim.kind,
            'published': dict(probe.get_publisher_names_and_types_by_node(
                'crane_absorber', f'/{namespace}')),
            'subscribed': dict(probe.get_subscriber_names_and_types_by_node(
                'crane_absorber', f'/{namespace}')),
            'services': dict(probe.get_service_names_and_types_by_node(
                'crane_absorber', f'/{namespace}')),
            'descriptors': dict(zip(names, described.descriptors)),
            'parameters': {n: node.get_parameter(n).value for n in names},
            'qos': {}}
    for key, lookup in (('pub', probe.get_publishers_info_by_topic),
                        ('sub', probe.get_subscriptions_info_by_topic)):
        for topic in info['published' if key == 'pub' else 'subscribed']:
            info['qos'][(key, topic)] = [i.qos_profile for i in lookup(topic)
                                         if i.node_namespace == f'/{namespace}']
    return info


def expected_topics(rows, info, namespace):
    """Return ``{graph name: row}`` of the rows a node should have."""
    expected = {}
    for row in rows:
        name = row_name(row, 'topic')
        needs = condition(row)
        if needs and not info['values'].get(needs):
            continue
        if '<field>' in name:
            for field in fields_of(row['meaning']).get(info['kind'], ()):
                expected[graph_name(name.replace('<field>', field), namespace)] = row
        else:
            expected[graph_name(name, namespace)] = row
    return expected


def fields_of(text):
    """Return ``{kind: [field, ...]}`` of a cell listing ```a`, `b` (kind); ...``."""
    found = {}
    for part in text.split(';'):
        match = re.search(r'\((\w+)\)\s*$', part.strip())
        if match:
            found[match.group(1)] = doc_tables.code_names(part[:part.rindex('(')])
    return found


def check_qos(row, profiles, topic):
    qos = row['QoS']
    assert profiles, topic
    for profile in profiles:
        reliability = (ReliabilityPolicy.BEST_EFFORT if 'best effort' in qos
                       else ReliabilityPolicy.RELIABLE)
        assert profile.reliability == reliability, (topic, qos, profile)
        durability = (DurabilityPolicy.TRANSIENT_LOCAL if 'transient local' in qos
                      else DurabilityPolicy.VOLATILE)
        assert profile.durability == durability, (topic, qos, profile)


@pytest.mark.dds
@pytest.mark.slow
@pytest.mark.parametrize('direction, section', [('published', 'Published topics'),
                                                ('subscribed', 'Subscribed topics')])
def test_the_topic_tables_are_the_nodes_topics(nodes, direction, section):
    rows = doc_tables_by('topic', section)
    assert rows, section
    for namespace, info in nodes.items():
        expected = expected_topics(rows, info, namespace)
        actual = {t: types for t, types in info[direction].items() if t not in STANDARD_TOPICS}
        assert set(actual) - set(expected) == set(), (namespace, 'not in the doc')
        assert set(expected) - set(actual) == set(), (namespace, 'not on the node')
        for topic, row in expected.items():
            package, name = ros_type(row['type'])
            assert actual[topic] == [f'{package}/msg/{name}'], (topic, row['type'])
            check_qos(row, info['qos'][(direction[:3], topic)], topic)
    for topic in STANDARD_TOPICS:
        assert f'`{topic}`' in DOC.read_text(), topic


@pytest.mark.dds
@pytest.mark.slow
def test_the_service_table_is_the_nodes_services(nodes):
    rows = doc_tables_by('service', 'Services')
    assert rows
    text = section_text('Services')
    for namespace, info in nodes.items():
        expected = {graph_name(row_name(row, 'service'), namespace): row for row in rows}
        own = {s: t for s, t in info['services'].items()
               if not t[0].startswith(STANDARD_SERVICE_TYPES)}
        assert set(own) == set(expected), namespace
        for service, row in expected.items():
            package, name = ros_type(row['type'])
            assert own[service] == [f'{package}/srv/{name}'], (service, row['type'])
        for service in set(info['services']) - set(own):
            short = service.rsplit('/', 1)[1]
            assert f'`{short}`' in text or f'/{short}`' in text, \
                f'standard service {short} not named in the Services section'


def parameter_rows():
    """Return ``{name: row}`` of every parameter table of the doc (header ``name``)."""
    rows = {}
    for table in doc_tables.tables(DOC.read_text()):
        if table.header[0] == 'name' and 'kinds' in table.header:
            for row in table.rows:
                name = row_name(row, 'name')
                assert name not in rows, f'{name} listed twice'
                rows[name] = row
    return rows


def kinds_of(row):
    text = row['kinds'].strip()
    return set(cases.KINDS) if not text else {k.strip() for k in text.split(',')}


def check_descriptor(name, row, descriptor):
    if 'allowed' not in row:                 # a read-only view: | name | type | kinds |
        wanted = {'double': ParameterType.PARAMETER_DOUBLE,
                  'string': ParameterType.PARAMETER_STRING}[row['type'].strip()]
        assert descriptor.type == wanted and descriptor.read_only, (name, row['type'])
        return
    allowed = row['allowed'].strip()
    range_match = re.fullmatch(r'(integer in )?\[([^,\]]+), ([^\]]+)\]', allowed)
    if range_match:
        integer = bool(range_match.group(1))
        wanted = ParameterType.PARAMETER_INTEGER if integer else ParameterType.PARAMETER_DOUBLE
        assert descriptor.type == wanted, (name, allowed, descriptor.type)
        ranges = descriptor.integer_range if integer else descriptor.floating_point_range
        assert len(ranges) == 1, (name, 'no range on the node')
        low, high = ranges[0].from_value, ranges[0].to_value
        assert (f'{low:g}', f'{high:g}') == (range_match.group(2), range_match.group(3)), \
            (name, allowed, low, high)
    elif allowed in _TYPES:
        assert descriptor.type == _TYPES[allowed], (name, allowed, descriptor.type)
    else:
        choices = [c.strip() for c in allowed.split('|')]
        assert len(choices) > 1, (name, f'cannot read the allowed cell {allowed!r}')
        assert descriptor.type == ParameterType.PARAMETER_STRING, (name, descriptor.type)
        assert re.findall(r"'([^']*)'", descriptor.additional_constraints) == choices, \
            (name, allowed, descriptor.additional_constraints)
    assert descriptor.read_only == (row['read-only'].strip() == 'yes'), (name, row['read-only'])
    unit = re.search(r' \[([^\]]+)\]$', descriptor.description)
    assert (unit.group(1) if unit else '') == row['unit'].strip(), (name, row['unit'])


def shown_default(value):
    """Return a value the way the table's default column writes it."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, float) and math.isnan(value):
        return 'nan'
    return f'{value:g}'


@pytest.mark.dds
@pytest.mark.slow
def test_the_parameter_tables_are_the_nodes_parameters(nodes):
    rows = parameter_rows()
    assert 'payload.mass' in rows and 'use_sim_time' in rows
    for namespace, info in nodes.items():
        expected = set()
        for name, row in rows.items():
            if info['kind'] in kinds_of(row):
                expected.add(name)
        actual = set(info['descriptors'])
        assert actual - expected == set(), (namespace, 'not in the doc')
        assert expected - actual == set(), (namespace, 'not on the node')
        for name in sorted(actual):
            row = rows[name]
            check_descriptor(name, row, info['descriptors'][name])
            if name not in info['values'] and row.get('default', '').strip():
                assert shown_default(info['parameters'][name]) == row['default'].strip(), \
                    (namespace, name, info['parameters'][name], row['default'])


def test_the_tables_are_read_whole():
    """The parser sees every row: each `| `name` |` line of the doc is a row it read."""
    text = DOC.read_text()
    listed = re.findall(r'^\| `([^`]+)` \|', text, flags=re.M)
    read = [doc_tables.code_names(first)[0] for table in doc_tables.tables(text)
            for first in [table.header[0]] + [row[table.header[0]] for row in table.rows]
            if doc_tables.code_names(first)]
    assert collections.Counter(listed) - collections.Counter(read) == collections.Counter()
    assert {'payload.mass', 'joint_states', 'reset'} <= set(listed)


# -- docs/bags.md: the recorded topics ----------------------------------------------------------

BAGS_DOC = REPO / 'docs' / 'bags.md'


def recorded_rows():
    """Return the rows of bags.md's table of recorded topics."""
    for table in doc_tables.tables(BAGS_DOC.read_text()):
        if table.header[:2] == ['topic', 'type'] and any(
                'rate' in h for h in table.header):
            return table.rows
    raise AssertionError('docs/bags.md has no table of the recorded topics')


@pytest.mark.dds
@pytest.mark.slow
def test_the_recorded_topics_table_is_what_a_recording_holds(tmp_path):
    from crane_absorber import bags
    ros = Ros(DOMAIN + 1)
    try:
        ros.start(**{'record.enabled': True, 'record.directory': str(tmp_path),
                     'publish_clock': True})
        subscribed = sorted(dict(ros.probe.get_subscriber_names_and_types_by_node(
            'crane_absorber', '/')))
        ros.spin_for(0.5)
        ros.set_parameters('/crane_absorber', **{'record.enabled': False})
        (path,) = [p for p in tmp_path.iterdir() if p.is_dir()]
        with bags.open_bag(path, require_metadata=True) as reader:
            recorded = set(reader.topics)
    finally:
        ros.close()
    documented = set()
    for row in recorded_rows():
        for name in doc_tables.code_names(row['topic']):
            if name.endswith('/*'):
                documented |= {t for t in subscribed if t.startswith('/' + name[:-1])}
            else:
                documented.add(name if name.startswith('/') else '/' + name)
    assert len(recorded) >= 15 and '/tuning/damping' in recorded, recorded
    assert documented - recorded == set(), 'in docs/bags.md, not in a recording'
    assert recorded - documented == set(), 'in a recording, not in docs/bags.md'


# -- the diagnostics table ------------------------------------------------------------------------

def key_matches(key, documented):
    """Return True if ``key`` is a documented key or fits a pattern (``rejected.<source>``)."""
    for name in documented:
        if '<' in name:
            pattern = re.escape(name[:name.index('<')]) + r'.+'
            if re.fullmatch(pattern, key):
                return True
        elif name == key:
            return True
    return False


@pytest.mark.dds
@pytest.mark.slow
def test_the_diagnostics_table_is_what_the_node_reports(tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    rows = doc_tables_by('status', 'Diagnostics')
    documented = {row_name(row, 'status'): [k for k in doc_tables.code_names(row['keys'])
                                            if re.fullmatch(r'[\w.<>]+', k)]   # not examples
                  for row in rows}
    ros = Ros(DOMAIN + 1)
    reported = {}
    try:
        arrays = ros.collect(DiagnosticArray, '/diagnostics')
        ros.start(**{'record.enabled': True, 'record.directory': str(tmp_path),
                     'publish.diagnostics_rate': 10.0})
        assert ros.spin_until(lambda: len(arrays) >= 2)
        ros.set_parameters('/crane_absorber', **{'record.enabled': False})
        count = len(arrays)
        assert ros.spin_until(lambda: len(arrays) >= count + 2)
        for array in arrays:
            for status in array.status:
                node, _, name = status.name.partition(': ')
                assert node == '/crane_absorber' and status.hardware_id == node, status.name
                reported.setdefault(name, set()).update(v.key for v in status.values)
    finally:
        ros.close()
    assert set(reported) == set(documented)
    for name, keys in reported.items():
        assert [k for k in sorted(keys) if not key_matches(k, documented[name])] == [], name
        exact = {k for k in documented[name] if '<' not in k}
        assert exact - keys == set(), (name, 'documented, never reported')
