"""
The version is in one place, package.xml's <version>: setup.py, the package and CHANGELOG.rst.

setup.py reads it from package.xml (run here as setup.py itself defines it, without running
setup()); ``crane_absorber.__version__`` of the source tree reads it too; the top section of
CHANGELOG.rst (the catkin/bloom format, parsed with catkin_pkg) is that version. The
repository has the Apache-2.0 text package.xml names.
"""

import ast
from pathlib import Path
import subprocess
import sys
import xml.etree.ElementTree as ElementTree

import pytest

ROOT = Path(__file__).resolve().parents[1]


def manifest_version():
    return ElementTree.parse(str(ROOT / 'package.xml')).getroot().findtext('version')


def setup_version():
    """Return the version setup.py passes to setup(): its own code, setup() not run."""
    tree = ast.parse((ROOT / 'setup.py').read_text(), filename='setup.py')
    call = next(node for node in ast.walk(tree)
                if isinstance(node, ast.Call) and getattr(node.func, 'id', None) == 'setup')
    keyword = next(kw.value for kw in call.keywords if kw.arg == 'version')
    assert not isinstance(keyword, ast.Constant), 'setup.py states a version of its own'
    body = [node for node in tree.body
            if isinstance(node, (ast.Import, ast.ImportFrom, ast.FunctionDef))
            or (isinstance(node, ast.Assign) and any(
                getattr(t, 'id', '') == 'HERE' for t in node.targets))]
    namespace = {'__file__': str(ROOT / 'setup.py')}
    exec(compile(ast.Module(body=body, type_ignores=[]), 'setup.py', 'exec'), namespace)
    return eval(compile(ast.Expression(keyword), 'setup.py', 'eval'), namespace)


def package_version():
    """Return ``crane_absorber.__version__`` of the source tree, in a fresh interpreter."""
    code = 'import crane_absorber; print(crane_absorber.__version__)'
    done = subprocess.run([sys.executable, '-c', code], cwd=str(ROOT), capture_output=True,
                          text=True, timeout=60, check=True,
                          env={'PYTHONPATH': str(ROOT), 'PATH': '/usr/bin:/bin'})
    return done.stdout.strip()


def changelog_versions():
    changelog = pytest.importorskip('catkin_pkg.changelog')
    parsed = changelog.get_changelog_from_path(str(ROOT / 'CHANGELOG.rst'), 'crane_absorber')
    assert parsed is not None, 'CHANGELOG.rst does not parse'
    return [version for version, _, _ in parsed.foreach_version()]


def test_one_version_everywhere():
    version = manifest_version()
    assert version and version.count('.') == 2, version
    assert setup_version() == version
    assert package_version() == version
    assert changelog_versions()[0] == version


def test_the_changelog_is_in_the_bloom_format():
    text = (ROOT / 'CHANGELOG.rst').read_text()
    lines = text.splitlines()
    assert lines[1] == 'Changelog for package crane_absorber'
    assert set(lines[0]) == set(lines[2]) == {'^'} and len(lines[0]) >= len(lines[1])
    versions = changelog_versions()
    assert versions == sorted(versions, key=lambda v: tuple(map(int, v.split('.'))),
                              reverse=True)


def test_the_license_is_the_one_package_xml_names():
    root = ElementTree.parse(str(ROOT / 'package.xml')).getroot()
    assert root.findtext('license') == 'Apache-2.0'
    text = (ROOT / 'LICENSE').read_text()
    assert 'Apache License' in text and 'Version 2.0, January 2004' in text
    assert 'TERMS AND CONDITIONS FOR USE, REPRODUCTION, AND DISTRIBUTION' in text
    assert 'END OF TERMS AND CONDITIONS' in text
