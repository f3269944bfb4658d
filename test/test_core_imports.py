"""The scientific core imports neither ROS nor plotting: checked in a clean interpreter."""

import importlib.util
import json
import os
import pathlib
import subprocess
import sys

import pytest

CORE = ('model', 'dynamics', 'integrate', 'linear', 'tuning', 'amplitude', 'studies')
"""The named core (ARCHITECTURE.md): checked whenever the module exists."""
GLUE = ('node', 'bag')
"""Modules allowed to import rclpy; modules named ``*plots`` may import matplotlib."""
FORBIDDEN = ('rclpy', 'matplotlib')
PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[1]


def other_library_modules():
    """Every other module of the package that is neither glue nor plotting: pure too."""
    names = sorted(p.stem for p in (PACKAGE_ROOT / 'crane_absorber').glob('*.py'))
    return tuple(n for n in names if n != '__init__' and n not in CORE and n not in GLUE
                 and not n.endswith('plots'))

PROBE = '''
import importlib, json, sys
names = sys.argv[1:]
for name in names:
    importlib.import_module('crane_absorber.' + name)
loaded = sorted({m.split('.')[0] for m in sys.modules})
print(json.dumps(loaded))
'''


def present_core():
    """(present, missing) core module names of this checkout."""
    present = [n for n in CORE if (PACKAGE_ROOT / 'crane_absorber' / f'{n}.py').exists()]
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
    if missing:
        # Not a failure: the core grows module by module. Say which ones were not checked.
        print('core modules not present (not checked): ' + ', '.join(missing))


@pytest.mark.parametrize('name', CORE)
def test_core_module_imports_neither_ros_nor_matplotlib(name):
    if not (PACKAGE_ROOT / 'crane_absorber' / f'{name}.py').exists():
        pytest.skip(f'crane_absorber/{name}.py is not present; missing core modules: '
                    + ', '.join(present_core()[1]))
    loaded = top_level_modules_after_import([name])
    assert 'crane_absorber' in loaded
    assert not loaded & set(FORBIDDEN), sorted(loaded & set(FORBIDDEN))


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
