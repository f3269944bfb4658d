"""
The report's layout rules: matplotlib only through crane_absorber.plotting, and lazily.

Checked in fresh interpreters: importing the report's command loads no matplotlib (it is
imported when the first figure is drawn); importing any plotting module sets the Agg backend
before pyplot is loaded. And a computed verdict of the numbers table must say why.
"""

import json
import os
import pathlib
import subprocess
import sys

from crane_absorber.errors import ParameterError
from crane_absorber.report.settings import Row
import pytest

PACKAGE_ROOT = pathlib.Path(__file__).resolve().parents[2]


def run_probe(code, backend='svg'):
    """
    Run ``code`` in a fresh interpreter on this checkout; return its last stdout line.

    ``MPLBACKEND`` is set to ``backend``, so that only the package's own choice gives Agg.
    """
    env = dict(os.environ, MPLBACKEND=backend)
    env['PYTHONPATH'] = str(PACKAGE_ROOT)
    out = subprocess.run([sys.executable, '-s', '-c', code], env=env, cwd=str(PACKAGE_ROOT),
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip().splitlines()[-1]


def test_report_command_imports_no_matplotlib():
    code = ('import json, sys\n'
            'import crane_absorber.reproduce, crane_absorber.report.cli\n'
            "print(json.dumps('matplotlib' in sys.modules))")
    assert json.loads(run_probe(code)) is False


@pytest.mark.parametrize('module', ['report', 'studies', 'telemetry'])
def test_every_plotting_module_draws_on_agg(module):
    code = ('import json, importlib\n'
            f"importlib.import_module('crane_absorber.plotting.{module}')\n"
            'import matplotlib\n'
            'print(json.dumps(matplotlib.get_backend().lower()))')
    assert json.loads(run_probe(code)) == 'agg'


def test_computed_verdict_needs_a_reason():
    with pytest.raises(ParameterError):
        Row('Fig 0', 'a quantity', 'paper', 'ours', 'differs')
    with pytest.raises(ParameterError):
        Row('Fig 0', 'a quantity', 'paper', 'ours', 'maybe', 'why')
    assert Row('Fig 0', 'a quantity', 'paper', 'ours', 'new').why == ''
