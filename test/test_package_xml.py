"""
package.xml resolves with rosdep for the apt Jazzy user (Ubuntu 24.04), and Dask is optional.

Every dependency key of package.xml must be a Jazzy package or a rosdep key listed in
test/rosdep_keys.yaml, which names the files of ros/rosdistro and the snapshot it was read
from. Dask has no rosdep key: it is no dependency, and the cluster options say what to
install when it is missing (checked here with dask and distributed made unimportable).
"""

import contextlib
import io
from pathlib import Path
import re
import sys
import xml.etree.ElementTree as ElementTree

from crane_absorber import cluster
from crane_absorber.errors import ClusterError
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
MANIFEST = ROOT / 'package.xml'
KEYS = Path(__file__).resolve().parent / 'rosdep_keys.yaml'
LAUNCH_PLAN = ROOT / 'crane_absorber' / 'tools' / '_launch_plan.py'
DEPEND_TAGS = ('depend', 'build_depend', 'build_export_depend', 'buildtool_depend',
               'buildtool_export_depend', 'exec_depend', 'test_depend', 'doc_depend')


def manifest_keys(tags=DEPEND_TAGS):
    """Return {tag: [key, ...]} of package.xml's dependencies."""
    root = ElementTree.parse(str(MANIFEST)).getroot()
    return {tag: [element.text.strip() for element in root.findall(tag)] for tag in tags}


def allowed_keys():
    """Return the set of keys test/rosdep_keys.yaml allows (Jazzy packages and rosdep keys)."""
    listed = yaml.safe_load(KEYS.read_text())
    packages = {name for names in listed['jazzy_packages'].values() for name in names}
    return packages | set(listed['rosdep_keys'])


def test_the_key_list_states_its_source_and_date():
    header = KEYS.read_text().split('\n\n')[0]
    for source in ('ros/rosdistro', 'jazzy/distribution.yaml', 'rosdep/python.yaml',
                   'rosdep/base.yaml'):
        assert source in header, source
    assert re.search(r'snapshot of \d{4}-\d{2}-\d{2}', header), header


def test_every_dependency_is_a_listed_key():
    allowed = allowed_keys()
    unknown = {tag: [k for k in keys if k not in allowed]
               for tag, keys in manifest_keys().items()}
    assert not any(unknown.values()), (
        f'package.xml keys not in {KEYS.name} (a Jazzy package or a rosdep key found in '
        f'ros/rosdistro): {unknown}')
    assert manifest_keys()['exec_depend'], 'package.xml has no exec_depend at all'


def test_dask_is_not_a_dependency():
    keys = [k for keys in manifest_keys().values() for k in keys]
    assert not [k for k in keys if 'dask' in k or 'distributed' in k], keys
    listed = allowed_keys()
    assert not [k for k in listed if 'dask' in k or 'distributed' in k], listed


def test_the_tests_and_the_mcap_library_are_dependencies():
    keys = manifest_keys()
    assert {'python3-pytest', 'ament_flake8', 'ament_pep257'} <= set(keys['test_depend'])
    assert 'mcap-ros2-support' in keys['exec_depend']     # pulls the mcap library
    assert 'python3-mcap-pip' not in keys['exec_depend']  # not a rosdep key


def test_what_the_launch_file_starts_is_an_exec_depend():
    if not LAUNCH_PLAN.is_file():
        pytest.skip('no launch plan in this tree')
    started = set(re.findall(r"package='([a-z0-9_]+)'", LAUNCH_PLAN.read_text()))
    started -= {'crane_absorber'}
    assert started, 'the launch plan starts no package'
    exec_depend = set(manifest_keys()['exec_depend'])
    assert started <= exec_depend, started - exec_depend
    assert {'launch', 'launch_ros'} <= exec_depend


# --- Dask missing ---------------------------------------------------------------------------

@pytest.fixture
def without_dask(monkeypatch):
    """Make ``import dask`` and ``import distributed`` fail as on a machine without them."""
    for name in list(sys.modules):
        if name.split('.')[0] in ('dask', 'distributed'):
            monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, 'dask', None)          # None: ImportError on import
    monkeypatch.setitem(sys.modules, 'distributed', None)


def test_workers_without_dask_say_what_to_install(without_dask):
    with pytest.raises(ClusterError) as caught:
        cluster.DaskExecutor.local(2)
    message = str(caught.value)
    assert message.startswith('--workers needs dask and distributed')
    assert cluster.DASK_INSTALL in message
    assert 'python3-dask python3-distributed' in message and 'pip install dask' in message


def test_scheduler_without_dask_says_what_to_install(without_dask):
    with pytest.raises(ClusterError) as caught:
        cluster.DaskExecutor.connect('tcp://127.0.0.1:9', timeout=1.0)
    assert str(caught.value).startswith('--scheduler needs dask and distributed')
    assert cluster.DASK_INSTALL in str(caught.value)


def test_a_study_command_without_dask_ends_in_one_error_line(without_dask, tmp_path):
    from crane_absorber.tools import sweep
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = sweep.main(['--points', '3', '--settle', '1', '--measure', '1',
                             '--steps-per-period', '8', '--zone-points', '0', '--no-plot',
                             '--out', str(tmp_path / 'out'), '--workers', '2'])
    lines = err.getvalue().strip().splitlines()
    assert status == 1, err.getvalue()
    assert lines[-1].startswith('ERROR: --workers needs dask and distributed'), lines
    assert cluster.DASK_INSTALL in lines[-1]
    assert 'Traceback' not in err.getvalue()


def test_the_help_of_the_cluster_options_says_what_to_install():
    from crane_absorber.tools import map as map_tool
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        map_tool.main(['--help'])
    text = ' '.join(out.getvalue().split())
    assert 'need dask and distributed' in text
    assert ' '.join(cluster.DASK_INSTALL.split()) in text
