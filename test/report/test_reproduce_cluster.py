"""
``python -m crane_absorber.reproduce --workers 2``: the same numbers as in one process.

The quick report's Monte Carlo runs, design chart and whirling runs go in chunks to a local Dask
cluster; every number of reproduction_numbers.json (timings aside) is the same.
"""

import json

from crane_absorber.report import cli
import pytest

pytest.importorskip('distributed')

SECTIONS = ['broadband', 'design', 'whirling']


def _numbers(folder):
    """Return the numbers JSON of a report without its timings."""
    def strip(doc):
        if isinstance(doc, dict):
            return {k: strip(v) for k, v in doc.items() if 'second' not in k}
        if isinstance(doc, list):
            return [strip(v) for v in doc]
        return doc
    return strip(json.loads((folder / 'reproduction_numbers.json').read_text()))


@pytest.mark.slow
@pytest.mark.cluster
def test_the_quick_report_on_two_workers_has_the_numbers_of_one_process(tmp_path, capsys):
    args = ['--quick', '--sections'] + SECTIONS
    assert cli.main(args + ['--out', str(tmp_path / 'here')]) == 0
    assert cli.main(args + ['--out', str(tmp_path / 'there'), '--workers', '2']) == 0
    printed = capsys.readouterr().out
    assert 'studies run in this process' in printed
    assert 'studies run a local cluster: 2 workers' in printed
    here, there = _numbers(tmp_path / 'here'), _numbers(tmp_path / 'there')
    assert all(here['sections'][name]['data'] for name in SECTIONS)
    assert here == there


def test_bad_execution_options_of_the_report_are_one_error_line(tmp_path, capsys):
    assert cli.main(['--quick', '--sections', 'design', '--out', str(tmp_path), '--workers',
                     '2', '--scheduler', 'tcp://127.0.0.1:1']) == 1
    assert capsys.readouterr().err.startswith('ERROR: workers = 2')
    assert cli.main(['--quick', '--sections', 'design', '--out', str(tmp_path), '--workers',
                     '0']) == 1
    assert 'workers' in capsys.readouterr().err
