"""The scientific core imports neither ROS nor plotting: checked in a clean interpreter."""

import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import pytest

CORE = ('model', 'dynamics', 'integrate', 'linear', 'tuning', 'amplitude', 'studies.steady',
        'identification')
"""The named core (docs/architecture.md): every one of them must exist."""
GLUE_PACKAGES = ('ros', 'bags', 'tools')
"""Sub-packages allowed to import rclpy (the node, the bag layer, the commands)."""
PLOTTING_PACKAGES = ('plotting', 'report')
"""Sub-packages allowed to import matplotlib (the report imports it through plotting)."""
FORBIDDEN = ('rclpy', 'matplotlib')
PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[1]


def library_modules():
    """Every module of the package as a dotted name relative to ``crane_absorber``."""
    base = PACKAGE_ROOT / 'crane_absorber'
    names = []
    for path in sorted(base.rglob('*.py')):
        parts = list(path.relative_to(base).with_suffix('').parts)
        if parts[-1] == '__init__':
            parts = parts[:-1]
        if parts and parts[-1] != '__main__':
            names.append('.'.join(parts))
    return names


def other_library_modules():
    """Every other module of the package that is neither glue nor plotting: pure too."""
    return tuple(n for n in library_modules() if n not in CORE
                 and n.split('.')[0] not in GLUE_PACKAGES + PLOTTING_PACKAGES
                 and n != 'reproduce')


PROBE = """
import importlib, json, sys
names = sys.argv[1:]
for name in names:
    importlib.import_module('crane_absorber.' + name)
loaded = sorted({m.split('.')[0] for m in sys.modules})
print(json.dumps(loaded))
"""


def module_path(name):
    """Return the file of dotted module ``name`` (a module file or a package's __init__)."""
    base = PACKAGE_ROOT / 'crane_absorber' / pathlib.Path(*name.split('.'))
    return base.with_suffix('.py') if base.with_suffix('.py').exists() else base / '__init__.py'


def present_core():
    """(present, missing) core module names of this checkout."""
    present = [n for n in CORE if module_path(n).exists()]
    return present, [n for n in CORE if n not in present]


def top_level_modules_after_import(names):
    """Top-level modules loaded by a fresh interpreter after importing ``names``."""
    env = dict(os.environ)
    env['PYTHONPATH'] = os.pathsep.join([str(PACKAGE_ROOT)]
                                        + [p for p in env.get('PYTHONPATH', '').split(os.pathsep)
                                           if p])
    # -s: no user site-packages; PYTHONPATH is kept so that this checkout is imported.
    out = subprocess.run([sys.executable, '-s', '-c', PROBE, *names], env=env,
                         cwd=str(PACKAGE_ROOT), capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def test_core_is_present():
    present, missing = present_core()
    assert 'model' in present and 'dynamics' in present, present
    assert not missing, missing


@pytest.mark.parametrize('name', CORE)
def test_core_module_imports_neither_ros_nor_matplotlib(name):
    assert module_path(name).exists(), name
    loaded = top_level_modules_after_import([name])
    assert 'crane_absorber' in loaded
    assert not loaded & set(FORBIDDEN), sorted(loaded & set(FORBIDDEN))


@pytest.mark.slow
def test_whole_library_together_imports_neither_ros_nor_matplotlib():
    """The named core and every other non-glue, non-plotting module, in one interpreter."""
    present, _ = present_core()
    others = list(other_library_modules())
    loaded = top_level_modules_after_import(present + others)
    assert not loaded & set(FORBIDDEN), (sorted(loaded & set(FORBIDDEN)), others)


def test_probe_sees_a_forbidden_import():
    """The check can fail: importing matplotlib in the probe is reported."""
    if importlib.util.find_spec('matplotlib') is None:
        pytest.skip('matplotlib is not installed, nothing to detect')
    env = dict(os.environ, PYTHONPATH=str(PACKAGE_ROOT), MPLBACKEND='Agg')
    code = 'import matplotlib, sys, json; print(json.dumps(sorted(sys.modules)))'
    out = subprocess.run([sys.executable, '-s', '-c', code], env=env, capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'matplotlib' in json.loads(out.stdout)
