"""
The shipped Foxglove and PlotJuggler layouts and the sample bag fit the node's topics.

Every series a layout plots must name a topic the node publishes or records (with the type it
has in a recording) and a field that exists in that type; JointState series must name the
node's joints (PlotJuggler keys them by joint name, Foxglove by index, labelled with the name).
"""

import json
from pathlib import Path
import re
import xml.etree.ElementTree as ElementTree

from crane_absorber import bags
from crane_absorber.bags import analysis
import pytest

pytest.importorskip('rclpy.serialization')
import synthetic_bag as syn  # noqa: E402

JOINT_NAMES = pytest.importorskip('crane_absorber.ros.node').JOINT_NAMES

ROOT = Path(__file__).resolve().parents[2]
LAYOUTS = ROOT / 'docs' / 'layouts'
SAMPLE = ROOT / 'bags' / 'sample'


@pytest.fixture(scope='module')
def recorded_topics(tmp_path_factory):
    """Topic -> type of a recording in the root namespace (the sample if present)."""
    if SAMPLE.is_dir():
        with bags.open_bag(SAMPLE) as reader:
            return {name: info.type for name, info in reader.topics.items()}
    path = tmp_path_factory.mktemp('layouts') / 'run'
    syn.write_bag(path, duration=2.0)
    with bags.open_bag(path) as reader:
        return {name: info.type for name, info in reader.topics.items()}


def field_type(type_name, fields):
    """Walk ``fields`` through a message type; return the leaf's type string."""
    cls = bags.message_class(type_name)
    current = None
    for name in fields:
        if cls is None:
            raise AssertionError(f'{name} of {type_name}: {current} has no fields')
        known = cls.get_fields_and_field_types()
        assert name in known, f'{type_name} has no field {name!r} (fields: {sorted(known)})'
        current = known[name]
        inner = re.sub(r'^sequence<(.*?)(, \d+)?>$', r'\1', current)
        inner = re.sub(r'\[\d+\]$', '', inner)
        cls = bags.message_class(inner.replace('/', '/msg/', 1)) if '/' in inner else None
    return current


def foxglove_paths(config):
    for panel in config['configById'].values():
        for item in panel.get('paths', []):
            yield item['value'], item.get('label')
        if 'topicToRender' in panel:
            yield panel['topicToRender'], None
        if panel.get('xAxisVal') == 'custom':          # the orbit: x against a message path
            yield panel['xAxisPath']['value'], None


def test_foxglove_layout_names_the_node_topics(recorded_topics):
    config = json.loads((LAYOUTS / 'foxglove_layout.json').read_text())
    panels = set(config['configById'])

    def leaves(node):
        if isinstance(node, str):
            return {node}
        return leaves(node['first']) | leaves(node['second'])

    assert leaves(config['layout']) == panels
    three_d = next(v for k, v in config['configById'].items() if k.startswith('3D!'))
    for topic in three_d['topics']:
        assert recorded_topics[topic] == 'visualization_msgs/msg/MarkerArray'
    seen = set()
    for path, label in foxglove_paths(config):
        topic, _, rest = path.partition('.')
        assert topic in recorded_topics, f'{topic} is not a topic of the node'
        seen.add(topic)
        if not rest:
            continue
        fields = [re.sub(r'\{.*?\}|\[.*?\]', '', part) for part in
                  re.split(r'\.(?![^{]*\})', rest)]
        field_type(recorded_topics[topic], fields)
        index = re.match(r'(position|velocity|effort)\[(\d+)\]$', rest)
        if recorded_topics[topic] == analysis.JOINT_STATE_TYPE:
            assert index, f'{path}: JointState series must index an array'
            joint = JOINT_NAMES[int(index.group(2))]
            allowed = {'hoist': ('cable length', 'hoist speed')}.get(joint, (joint,))
            assert label in allowed, f'{path} is {joint}, labelled {label!r}'
    for relative in ('joint_states', 'payload/swing_amplitude', 'absorber/swing_amplitude',
                     'baseline/swing_amplitude', 'payload/position', 'diagnostics'):
        assert '/' + relative in seen
    orbit = config['configById']['Plot!orbit']
    assert orbit['xAxisPath']['value'] == '/payload/position.point.y'
    assert [p['value'] for p in orbit['paths']] == ['/payload/position.point.x']


def test_plotjuggler_layout_names_the_node_series(recorded_topics):
    tree = ElementTree.parse(LAYOUTS / 'plotjuggler_layout.xml')
    curves = tree.getroot().iter('curve')
    series = set()
    for curve in curves:
        names = [curve.get('curve_x'), curve.get('curve_y')] if curve.get('curve_x') \
            else [curve.get('name')]
        for name in names:
            assert name, ElementTree.tostring(curve)
            series.add(name)
    topics_used = set()
    for name in series:
        topic = max((t for t in recorded_topics if name.startswith(t + '/')), key=len,
                    default=None)
        assert topic is not None, f'{name}: no topic of the node'
        topics_used.add(topic)
        rest = name[len(topic) + 1:].split('/')
        if recorded_topics[topic] == analysis.JOINT_STATE_TYPE:
            joint, field = rest
            assert joint in JOINT_NAMES and field in ('position', 'velocity', 'effort'), name
        else:
            field_type(recorded_topics[topic], rest)
    for relative in ('joint_states', 'payload/swing_amplitude', 'absorber/swing_amplitude',
                     'baseline/swing_amplitude', 'payload/position'):
        assert '/' + relative in topics_used
    for joint in JOINT_NAMES:
        assert f'/joint_states/{joint}/position' in series


def test_layouts_are_installed_with_the_package():
    text = (ROOT / 'setup.py').read_text()
    assert "'docs/layouts/*'" in text


@pytest.mark.skipif(not SAMPLE.is_dir(), reason='bags/sample not generated yet')
def test_sample_bag_is_small_complete_and_analysable():
    size = sum(p.stat().st_size for p in SAMPLE.iterdir())
    assert size < 1_000_000
    with bags.open_bag(SAMPLE, require_metadata=True) as reader:
        topics = reader.topics
        duration = (reader.end_time_ns - reader.start_time_ns) / 1e9
    for relative in ('joint_states', 'payload/swing_amplitude', 'absorber/swing_amplitude',
                     'baseline/swing_amplitude', 'payload/position', 'diagnostics', 'markers',
                     'hoist_length', 'tuning/mode', 'external_force'):
        assert topics['/' + relative].message_count > 0, relative
    assert 20.0 <= duration <= 40.0
    result = analysis.analyze_bag(SAMPLE)
    assert [b.role for b in result.bodies] == ['payload', 'absorber', 'baseline']
    assert result.rejected_total >= 2
    assert result.hoist.length_max > result.hoist.length_min
    assert result.body('payload').reduction is not None
    # The Foxglove layout filters the diagnostics by this status name and key.
    inputs = result.diagnostics['/crane_absorber: inputs']
    assert int(inputs['rejected_commands']) == result.rejected_total


def test_make_sample_checks_inputs_and_renames_the_bag(tmp_path):
    import io
    from crane_absorber.tools import make_sample_bag as make_sample
    existing = tmp_path / 'exists'
    existing.mkdir()
    err = io.StringIO()
    assert make_sample.command(existing, err=err) == 1
    assert err.getvalue().startswith('ERROR:') and '--force' in err.getvalue()
    err = io.StringIO()
    assert make_sample.command(tmp_path / 'new', duration=5.0, err=err) == 1
    assert 'duration' in err.getvalue()
    recorded = tmp_path / 'scratch' / 'crane_absorber_20260101_000000'
    syn.write_bag(recorded, duration=1.0)
    output = tmp_path / 'bags' / 'sample'
    mcap_file = make_sample.finish(recorded, output)
    assert mcap_file == output / 'sample_0.mcap'
    assert sorted(p.name for p in output.iterdir()) == ['metadata.yaml', 'sample_0.mcap']
    with bags.open_bag(output, require_metadata=True) as reader:
        assert reader.metadata['relative_file_paths'] == ['sample_0.mcap']
        assert reader.message_count > 0


@pytest.mark.skipif(not SAMPLE.is_dir(), reason='bags/sample not generated yet')
def test_sample_bag_is_current():
    """The sample is of the 100 Hz loop, without overruns, and names its own file inside."""
    import yaml
    from mcap.reader import make_reader
    with open(SAMPLE / 'sample_0.mcap', 'rb') as stream:
        records = [m for m in make_reader(stream).iter_metadata() if m.name == 'rosbag2']
    embedded = yaml.safe_load(records[0].metadata['serialized_metadata'])
    assert embedded['relative_file_paths'] == ['sample_0.mcap']
    assert [f['path'] for f in embedded['files']] == ['sample_0.mcap']
    with bags.open_bag(SAMPLE, require_metadata=True) as reader:
        stamps = [m.log_time_ns for m in reader.messages(['/joint_states'], raw=True)]
        duration = (reader.end_time_ns - reader.start_time_ns) / 1e9
        last = [m.message for m in reader.messages(['/diagnostics'])][-1]
    spacing = sorted(b - a for a, b in zip(stamps, stamps[1:]))
    assert spacing[len(spacing) // 2] == 10_000_000          # 100 Hz telemetry
    assert len(stamps) >= 0.98 * duration * 100
    values = {kv.key: kv.value for status in last.status if status.name.endswith(
        ': simulation') for kv in status.values}
    assert values['overruns'] == '0'


def test_the_foxglove_indices_are_those_of_every_shipped_config_with_an_absorber():
    """Foxglove plots joint_states by index: 0-2 must be the same joints in every config."""
    from crane_absorber.live import description
    from crane_absorber.tools import sim
    for path in sorted((ROOT / 'config').glob('*.yaml')):
        settings = sim.load_config(sim.find_config(path.stem))
        names = description.joint_names(settings)
        if settings.get('absorber.kind', 'tri_pendulum') != 'none':
            assert names[:3] == JOINT_NAMES, path.stem
        assert names[-2:] == ('trolley', 'bridge'), path.stem
