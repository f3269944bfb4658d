"""
The package installs so that ``ros2 run crane_absorber <tool>`` finds every tool.

Two install paths are checked:

* the project venv made by ``.ci/setup`` (``pip install .`` plus the mirrored
  ``<venv>/lib/crane_absorber/<tool>`` executables), looked up through ament_index_python the
  way ``ros2 run`` does;
* a colcon build of a copy of the sources in a temporary workspace (the ROS-native path).
"""

import ast
import fnmatch
import importlib.metadata
import importlib.util
import os
from pathlib import Path
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import domains
import pytest

REPO = Path(__file__).resolve().parents[2]
PACKAGE = 'crane_absorber'
# Only for a tool that would touch DDS before parsing --help; keeps it off other tests' domains.
ROS_DOMAIN_ID = '9'
HELP_TIMEOUT_S = 60.0
COLCON_TIMEOUT_S = 120.0


def _setup_py_tree():
    return ast.parse((REPO / 'setup.py').read_text(), filename='setup.py')


def declared_tool_names():
    """Return setup.py's TOOL_NAMES list, read without running setup()."""
    for node in _setup_py_tree().body:
        if isinstance(node, ast.Assign) and any(
                isinstance(target, ast.Name) and target.id == 'TOOL_NAMES'
                for target in node.targets):
            return list(ast.literal_eval(node.value))
    raise AssertionError('setup.py defines no TOOL_NAMES list')


def expected_tools():
    """Return the tools the source tree provides: declared names whose module exists."""
    tools_dir = REPO / PACKAGE / 'tools'
    return sorted(name for name in declared_tool_names() if (tools_dir / (name + '.py')).is_file())


def console_scripts(distribution):
    """Return the sorted console-script names a distribution declares."""
    return sorted(ep.name for ep in distribution.entry_points if ep.group == 'console_scripts')


def child_env(ament_prefix_path, python_path=None):
    """Return an environment for a tool subprocess with an explicit ament search path."""
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = os.pathsep.join(str(p) for p in ament_prefix_path)
    env.pop('PYTHONPATH', None)
    if python_path:
        env['PYTHONPATH'] = os.pathsep.join(str(p) for p in python_path)
    env['ROS_DOMAIN_ID'] = str(domains.shifted(ROS_DOMAIN_ID))
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    return env


def run_help(executables, env):
    """Run every executable with --help at once; return {path: CompletedProcess-like tuple}."""
    running = {
        path: subprocess.Popen(
            [str(path), '--help'], env=env, stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for path in executables
    }
    results = {}
    for path, process in running.items():
        try:
            stdout, stderr = process.communicate(timeout=HELP_TIMEOUT_S)
        except subprocess.TimeoutExpired:
            process.kill()
            stdout, stderr = process.communicate()
        results[path] = (process.returncode, stdout, stderr)
    return results


def assert_help_works(results):
    failures = [
        '{} --help: exit {}\nstdout:\n{}\nstderr:\n{}'.format(path, code, out[-2000:], err[-2000:])
        for path, (code, out, err) in results.items()
        if code != 0 or 'usage' not in out.lower()
    ]
    assert not failures, '\n\n'.join(failures)


def ament_lookup(ament_prefix_path, monkeypatch):
    """Resolve the package prefix the way ros2 run does, on the given search path."""
    from ament_index_python.packages import get_package_prefix
    monkeypatch.setenv('AMENT_PREFIX_PATH', os.pathsep.join(str(p) for p in ament_prefix_path))
    return Path(get_package_prefix(PACKAGE))


# --- source tree ------------------------------------------------------------------------------

def test_every_tool_module_is_registered():
    tools_dir = REPO / PACKAGE / 'tools'
    modules = sorted(
        path.stem for path in tools_dir.glob('*.py') if not path.name.startswith('_')
    ) if tools_dir.is_dir() else []
    missing = [name for name in modules if name not in declared_tool_names()]
    assert not missing, 'tool modules not in setup.py TOOL_NAMES: {}'.format(missing)
    if modules:
        assert (tools_dir / '__init__.py').is_file(), (
            'crane_absorber/tools/__init__.py is missing: find_packages() skips the tools')


def test_versions_agree():
    # package.xml holds the version; setup.py and __version__ read it (test/test_version.py).
    manifest = ElementTree.parse(str(REPO / 'package.xml')).getroot()
    assert manifest.findtext('name') == PACKAGE
    setup_call = next(
        node for node in ast.walk(_setup_py_tree())
        if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup')
    keywords = {kw.arg: kw.value for kw in setup_call.keywords}
    assert ast.unparse(keywords['version']) == 'manifest_version()'


def test_at_least_one_tool_exists():
    assert expected_tools(), 'no tool module crane_absorber/tools/<name>.py for {}'.format(
        declared_tool_names())


# --- project venv (pip install . by .ci/setup) ------------------------------------------------

@pytest.fixture(scope='module')
def venv_distribution():
    """Return the crane_absorber distribution installed in the running interpreter."""
    try:
        distribution = importlib.metadata.distribution(PACKAGE)
    except importlib.metadata.PackageNotFoundError:
        if Path(sys.prefix).resolve() == (REPO / '.venv').resolve():
            pytest.fail('crane_absorber is not installed in .venv: run bash .ci/setup')
        pytest.skip('crane_absorber is not installed in {}; the project venv is made by '
                    'bash .ci/setup'.format(sys.prefix))
    return distribution


def test_venv_ament_index_finds_package(venv_distribution, monkeypatch):
    # The ROS wheels' .pth bootstrapper sets LD_LIBRARY_PATH only; .ci/setup's .pth adds the
    # venv prefix to AMENT_PREFIX_PATH. Do not rely on either here: pass it explicitly.
    prefix = ament_lookup([sys.prefix], monkeypatch)
    assert prefix.resolve() == Path(sys.prefix).resolve()
    assert (prefix / 'share' / PACKAGE / 'package.xml').is_file()
    for config in sorted((REPO / 'config').glob('*.yaml')):
        assert (prefix / 'share' / PACKAGE / 'config' / config.name).is_file(), config.name


def test_venv_start_up_hook_sets_ament_prefix_path(venv_distribution):
    if Path(sys.prefix).resolve() != (REPO / '.venv').resolve():
        pytest.skip('the AMENT_PREFIX_PATH start-up hook is written by .ci/setup into .venv')
    prefix = str(Path(sys.prefix))
    code = 'import os; print(os.environ.get("AMENT_PREFIX_PATH", ""))'
    for preset, wanted in ((None, [prefix]), ('/elsewhere', [prefix, '/elsewhere']),
                           (prefix, [prefix])):
        env = dict(os.environ)
        env.pop('AMENT_PREFIX_PATH', None)
        if preset is not None:
            env['AMENT_PREFIX_PATH'] = preset
        probe = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True,
                               text=True, timeout=HELP_TIMEOUT_S, check=True)
        assert probe.stdout.strip().split(os.pathsep) == wanted, (preset, probe.stdout)


def test_venv_installs_the_tools_of_the_source_tree(venv_distribution):
    assert console_scripts(venv_distribution) == expected_tools(), (
        'the venv is stale: run bash .ci/setup')


@pytest.mark.slow
def test_venv_executables_where_ros2_run_looks(venv_distribution, monkeypatch):
    prefix = ament_lookup([sys.prefix], monkeypatch)
    names = console_scripts(venv_distribution)
    assert names, 'the installed distribution declares no console script'
    executables = [prefix / 'lib' / PACKAGE / name for name in names]
    for path in executables:
        assert path.is_file(), path
        assert os.access(str(path), os.X_OK), path
    assert_help_works(run_help(executables, child_env([sys.prefix])))


# --- ROS-native path (colcon build) -----------------------------------------------------------

_IGNORED_AT_ROOT = {'.git', '.venv', 'build', 'install', 'log', 'bags', 'out', '.pytest_cache'}
_IGNORED_ANYWHERE = ['__pycache__', '*.pyc', '*.egg-info']


def _ignore(directory, names):
    ignored = {n for n in names if any(fnmatch.fnmatch(n, p) for p in _IGNORED_ANYWHERE)}
    if Path(directory).resolve() == REPO:
        ignored |= _IGNORED_AT_ROOT.intersection(names)
    return ignored


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    """Build a copy of the package with colcon; return the package's install prefix."""
    if importlib.util.find_spec('colcon_core') is None:
        pytest.skip('colcon is not importable in {}'.format(sys.executable))
    workspace = tmp_path_factory.mktemp('colcon_ws')
    shutil.copytree(str(REPO), str(workspace / 'src' / PACKAGE), ignore=_ignore)
    env = dict(os.environ)
    env.pop('PYTHONPATH', None)
    env['COLCON_HOME'] = str(workspace / 'colcon_home')
    command = [
        sys.executable, '-c', 'import sys; from colcon_core.command import main; sys.exit(main())',
        '--log-base', str(workspace / 'log'),
        'build', '--packages-select', PACKAGE,
        '--base-paths', str(workspace / 'src'),
        '--build-base', str(workspace / 'build'),
        '--install-base', str(workspace / 'install'),
    ]
    build = subprocess.run(
        command, cwd=str(workspace), env=env, stdin=subprocess.DEVNULL,
        capture_output=True, text=True, timeout=COLCON_TIMEOUT_S)
    assert build.returncode == 0, 'colcon build failed:\n{}\n{}'.format(
        build.stdout[-4000:], build.stderr[-4000:])
    return workspace / 'install' / PACKAGE


def _colcon_site_packages(install_prefix):
    found = sorted(install_prefix.glob('lib/python*/site-packages'))
    assert len(found) == 1, found
    return found[0]


@pytest.mark.slow
def test_colcon_install_layout(colcon_install, monkeypatch):
    prefix = ament_lookup([colcon_install], monkeypatch)
    assert prefix.resolve() == colcon_install.resolve()
    assert (prefix / 'share' / PACKAGE / 'package.xml').is_file()
    for config in sorted((REPO / 'config').glob('*.yaml')):
        assert (prefix / 'share' / PACKAGE / 'config' / config.name).is_file(), config.name
    site_packages = _colcon_site_packages(colcon_install)
    distributions = [
        d for d in importlib.metadata.distributions(path=[str(site_packages)])
        if d.metadata['Name'].replace('-', '_') == PACKAGE
    ]
    assert len(distributions) == 1, distributions
    assert console_scripts(distributions[0]) == expected_tools()


@pytest.mark.slow
def test_colcon_executables_where_ros2_run_looks(colcon_install, monkeypatch):
    prefix = ament_lookup([colcon_install], monkeypatch)
    site_packages = _colcon_site_packages(colcon_install)
    env = child_env([colcon_install], python_path=[site_packages])
    # The tools must run the colcon-installed code, not a copy in the running interpreter.
    probe = subprocess.run(
        [sys.executable, '-c', 'import crane_absorber; print(crane_absorber.__file__)'],
        cwd=str(colcon_install), env=env, capture_output=True, text=True,
        timeout=HELP_TIMEOUT_S, check=True)
    assert Path(probe.stdout.strip()).resolve().is_relative_to(colcon_install.resolve())
    names = expected_tools()
    assert names, 'no tool to look up'
    executables = [prefix / 'lib' / PACKAGE / name for name in names]
    for path in executables:
        assert path.is_file(), path
        assert os.access(str(path), os.X_OK), path
    assert sorted(p.name for p in (prefix / 'lib' / PACKAGE).iterdir()) == names
    assert_help_works(run_help(executables, env))
