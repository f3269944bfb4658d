"""
Check docstrings with pep257 the way ament_python packages do (ament_pep257 defaults).

Checked: the package, the tests, the benchmarks and setup.py.
"""

from pathlib import Path

from ament_pep257.main import main
import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = ['crane_absorber', 'test', 'bench', 'setup.py']


@pytest.mark.linter
@pytest.mark.pep257
def test_pep257(monkeypatch):
    monkeypatch.chdir(ROOT)
    rc = main(argv=PATHS)
    assert rc == 0, 'Found code style errors / warnings'
