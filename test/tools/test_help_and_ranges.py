"""
Every command's ``--help``, range errors and the package's bags found by name.

- ``<tool> --help`` shows ``usage: <tool>``, the executable's own name, in plain text (no reST
  markup); the study commands end with the two-line pointer to docs/cluster.md;
- a number option outside its range gets one sentence, whatever is wrong with the value
  (negative, zero, not a number, not finite), on the command line and in a call alike;
- ``replay sample`` and ``analyze sample`` find the bag installed in the package's share
  folder (a temporary prefix on ``AMENT_PREFIX_PATH`` here), and a name found nowhere is one
  ``ERROR:`` line naming the folders looked in.
"""

import ast
import contextlib
import importlib
import io
import json
from pathlib import Path
import re
import shutil
import sys

from crane_absorber import execution
from crane_absorber.report import cli as reproduce_cli
from crane_absorber.tools import _common, _share, analyze, make_sample_bag, replay
import pytest

ROOT = Path(__file__).resolve().parents[2]
SAMPLE = ROOT / 'bags' / 'sample'
MARKUP = re.compile(r'``|::|:(?:func|mod|class|data|meth|attr|obj|exc):`|\*\*')
STUDIES = ('map', 'sweep', 'tune')
"""The commands with --workers / --scheduler (python -m crane_absorber.reproduce too)."""


def tool_names():
    """Return setup.py's TOOL_NAMES whose module exists (what the install registers)."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    names = next(ast.literal_eval(node.value) for node in tree.body
                 if isinstance(node, ast.Assign)
                 and getattr(node.targets[0], 'id', '') == 'TOOL_NAMES')
    return [n for n in names if (ROOT / 'crane_absorber' / 'tools' / (n + '.py')).is_file()]


def run_main(main, argv):
    """Run ``main(argv)``; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:
            status = exc.code
    return status, out.getvalue(), err.getvalue()


def help_of(name):
    module = importlib.import_module('crane_absorber.tools.' + name)
    status, out, err = run_main(module.main, ['--help'])
    assert status == 0, err
    return out


# --- help texts -------------------------------------------------------------------------------

@pytest.mark.parametrize('name', tool_names())
def test_help_names_the_executable_in_plain_text(name):
    text = help_of(name)
    assert text.startswith(f'usage: {name} '), text.splitlines()[0]
    found = MARKUP.findall(text)
    assert not found, f'{name} --help shows reST markup {found}'


@pytest.mark.parametrize('name', STUDIES)
def test_study_help_ends_with_the_cluster_pointer(name):
    text = help_of(name).rstrip('\n')
    pointer = execution.CLUSTER_HELP
    assert text.endswith(pointer)
    assert len(pointer.splitlines()) == 2 and 'docs/cluster.md' in pointer
    assert 'digest' not in text and 'heartbeat' not in text   # the old epilogue's detail


def test_the_reproduction_help_ends_with_the_cluster_pointer():
    status, out, _ = run_main(reproduce_cli.main, ['--help'])
    assert status == 0 and out.rstrip('\n').endswith(execution.CLUSTER_HELP)
    assert not MARKUP.findall(out)


def test_the_pointer_leads_to_the_cluster_page():
    page = (ROOT / 'docs' / 'cluster.md').read_text()
    for words in ('--workers', '--scheduler', 'CRANE_ABSORBER_CONNECT_TIMEOUT',
                  'CRANE_ABSORBER_WORKERS_TIMEOUT', '--chunk', 'python3-dask'):
        assert words in page, words


# --- range errors -----------------------------------------------------------------------------

def refusal(main, argv):
    """Return argparse's message of a refused option: the text after 'argument OPTION: '."""
    status, _, err = run_main(main, argv)
    assert status == 2, err
    line = err.strip().splitlines()[-1]
    assert 'Traceback' not in err
    return line.split(': ', 3)[-1]


def without_value(message, text):
    """Return ``message`` with the echo of the refused value taken out."""
    return message.replace(repr(text), 'VALUE', 1)


@pytest.mark.parametrize('main, argv, option, values', [
    (replay.main, ['x'], '--rate', ('-1', '0', '-0', 'inf', 'nan', 'x', '')),
    (replay.main, ['x'], '--wait-for-acks', ('-1', '-0.5', 'inf', 'x')),
    (replay.main, ['x'], '--start-offset', ('-1', 'nan')),
    (analyze.main, ['x'], '--window', ('-1', '0', 'inf', 'x')),
    (make_sample_bag.main, [], '--duration', ('-1', '0', '1e9', 'nan', 'x')),
    (make_sample_bag.main, [], '--domain-id', ('-1', '102', '1.5', 'x')),
])
def test_one_sentence_for_every_value_out_of_range(main, argv, option, values):
    messages = {without_value(refusal(main, argv + [option, v]), v) for v in values}
    assert len(messages) == 1, messages
    message = messages.pop()
    assert message.startswith('VALUE is not allowed: expected '), message


def test_rate_names_its_unit():
    message = refusal(replay.main, ['x', '--rate', '-1'])
    assert message == ("'-1' is not allowed: expected a finite number > 0 (bag seconds per "
                       'wall-clock second)')


@pytest.mark.parametrize('parse, good, bad', [
    (_common.finite_float, '1.5', ('inf', 'x', '')),
    (_common.positive_int, '3', ('0', '-1', '1.5', 'x')),
    (_common.periods, '0', ('-1', 'inf', 'x')),
])
def test_the_study_option_types_share_the_wording(parse, good, bad):
    parse(good)
    messages = set()
    for text in bad:
        with pytest.raises(Exception) as caught:
            parse(text)
        messages.add(without_value(str(caught.value), text))
    assert len(messages) == 1 and messages.pop().startswith('VALUE is not allowed: expected ')


def test_a_call_gets_the_sentence_of_the_command_line():
    err = io.StringIO()
    assert replay.command('x', rate=-1.0, out=io.StringIO(), err=err) == 1
    negative = err.getvalue().strip()
    err = io.StringIO()
    assert replay.command('x', rate=0.0, out=io.StringIO(), err=err) == 1
    zero = err.getvalue().strip()
    assert negative.replace('-1.0', 'V') == zero.replace('0.0', 'V')
    assert negative == ('ERROR: --rate: -1.0 is not allowed: expected a finite number > 0 '
                        '(bag seconds per wall-clock second)')
    err = io.StringIO()
    assert make_sample_bag.command(duration=0.0, err=err, out=io.StringIO()) == 1
    assert err.getvalue().startswith('ERROR: --duration: 0.0 is not allowed: expected a '
                                     'finite number in (')


# --- the package's bags by name ---------------------------------------------------------------

@pytest.fixture
def installed_prefix(tmp_path, monkeypatch):
    """Return a prefix where ament finds crane_absorber with the sample bag; cwd elsewhere."""
    if not (SAMPLE / 'metadata.yaml').is_file():
        pytest.skip('no bags/sample in this tree')
    prefix = tmp_path / 'prefix'
    marker = prefix / 'share' / 'ament_index' / 'resource_index' / 'packages'
    marker.mkdir(parents=True)
    (marker / 'crane_absorber').write_text('')
    shutil.copytree(SAMPLE, prefix / 'share' / 'crane_absorber' / 'bags' / 'sample')
    elsewhere = tmp_path / 'elsewhere'
    elsewhere.mkdir()
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    monkeypatch.chdir(elsewhere)
    return prefix


def test_a_name_is_found_in_the_installed_share(installed_prefix):
    found = _share.find_bag('sample')
    assert found == installed_prefix / 'share' / 'crane_absorber' / 'bags' / 'sample'
    assert _share.bag_folders()[0] == found.parent


def test_analyze_sample_reads_the_installed_bag(installed_prefix):
    status, out, err = run_main(analyze.main, ['sample', '--json', '-'])
    assert status == 0, err
    assert json.loads(out)['bag'].startswith(str(installed_prefix))


def test_replay_sample_opens_the_installed_bag(installed_prefix):
    # A topic the bag lacks ends the replay before rclpy starts, naming the bag it opened.
    err = io.StringIO()
    status = replay.command('sample', topics=['/not_recorded'], out=io.StringIO(), err=err)
    bag = installed_prefix / 'share' / 'crane_absorber' / 'bags' / 'sample'
    assert status == 1 and f'are not in {bag};' in err.getvalue(), err.getvalue()


def test_a_path_is_taken_as_it_is(installed_prefix, tmp_path):
    local = Path('sample')
    shutil.copytree(SAMPLE, local)
    assert _share.find_bag('sample') == local       # the folder here comes first
    assert _share.find_bag(str(tmp_path / 'none')) == tmp_path / 'none'


@pytest.mark.parametrize('main', [analyze.main, replay.main])
def test_a_name_found_nowhere_says_where_it_looked(installed_prefix, main):
    status, _, err = run_main(main, ['no_such_bag'])
    line = err.strip().splitlines()[-1]
    assert status == 1 and line.startswith("ERROR: no bag at 'no_such_bag': not a path here")
    assert str(installed_prefix / 'share' / 'crane_absorber' / 'bags') in line
    assert str(Path(sys.prefix) / 'share' / 'crane_absorber' / 'bags') in line


def test_the_venv_install_has_the_sample_bag():
    if Path(sys.prefix).resolve() != (ROOT / '.venv').resolve():
        pytest.skip('the project venv is made by bash .ci/setup')
    installed = Path(sys.prefix) / 'share' / 'crane_absorber' / 'bags' / 'sample'
    assert sorted(p.name for p in installed.iterdir()) == sorted(
        p.name for p in SAMPLE.iterdir()), 'the venv is stale: run bash .ci/setup'
