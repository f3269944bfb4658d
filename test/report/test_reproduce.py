"""
Tests of the reproduction report (crane_absorber.report) in its --quick mode (tiny grids).

The quick run must produce every file of the full one: both reports, the numbers as JSON and
every figure; the numbers table must carry a verdict on every row, and the rows that the
paper's closed forms fix must hold those values (computed here, independently: Eq 27's root
by the quadratic formula, the numerical tuning b = 1 as 5 - sqrt 13, eta_lim, and
f1 / (Omega1 d1) for the payload alone).
"""

import io
import json
import math

from crane_absorber.report import cli
from crane_absorber.report import settings
import pytest

PAPER_FIGURES = ('paper_fig03.png', 'paper_fig04.png', 'paper_fig05.png', 'paper_fig06.png',
                 'paper_fig08.png', 'paper_fig10.png', 'paper_fig11.png', 'paper_fig12.png',
                 'paper_fig13.png')
BEYOND_FIGURES = ('beyond_damping_conventions.png', 'beyond_broadband.png',
                  'beyond_broadband_intensity.png', 'beyond_design_chart.png',
                  'beyond_wind_heading.png', 'beyond_wind_lengths.png', 'beyond_whirling.png')


@pytest.fixture(scope='module')
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp('reproduction')
    log = io.StringIO()
    assert cli.command(out, quick=True, stream=log) == 0
    numbers = json.loads((out / 'reproduction_numbers.json').read_text())
    return out, numbers, log.getvalue()


@pytest.mark.slow
def test_quick_run_writes_every_file(quick):
    out, numbers, log = quick
    for name in ('paper_reproduction.md', 'beyond_the_paper.md', 'reproduction_numbers.json'):
        assert (out / name).stat().st_size > 1000, name
    for name in PAPER_FIGURES + BEYOND_FIGURES:
        path = out / 'figures' / name
        assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n', name
    # Every figure is linked from a report.
    text = (out / 'paper_reproduction.md').read_text() + (out / 'beyond_the_paper.md').read_text()
    for name in PAPER_FIGURES + BEYOND_FIGURES:
        assert f'figures/{name}' in text
    # Every section was timed and the total printed.
    for name in settings.SECTIONS:
        assert name in log
        assert numbers['sections'][name]['seconds'] >= 0.0
    assert 'total' in log and numbers['total_seconds'] > 0.0


@pytest.mark.slow
def test_every_row_has_a_verdict_and_is_in_the_table(quick):
    out, numbers, _ = quick
    rows = numbers['rows']
    assert len(rows) >= 25
    text = (out / 'paper_reproduction.md').read_text()
    table = text.split('## Every number the paper states, next to ours')[1]
    table = table.split('## Runtime')[0]
    lines = [line for line in table.splitlines() if line.startswith('| ') and
             not line.startswith('| where')]
    assert len(lines) == len(rows)
    for row, line in zip(rows, lines):
        assert row['verdict'] in settings.VERDICTS
        assert f'**{row["verdict"]}**' in line
        if row['verdict'] == 'differs':
            assert row['why'], row          # a difference always says why
    verdicts = {r['verdict'] for r in rows}
    assert {'reproduced', 'differs', 'new'} <= verdicts


def _row(numbers, where, contains):
    found = [r for r in numbers['rows'] if r['where'] == where and contains in r['quantity']]
    assert len(found) == 1, (where, contains)
    return found[0]


@pytest.mark.slow
def test_closed_form_rows(quick):
    _, numbers, _ = quick
    mu, eta = 0.05, 10.0
    k = eta * (1 + mu) ** 2
    eq27 = (k - math.sqrt(k * k - 4 * (k + 2))) / 2
    row = _row(numbers, 'Fig 11 / Eq 27', 'Den Hartog gamma')
    assert row['paper'] == '1.3456' and row['verdict'] == 'reproduced'
    assert f'{eq27:.5f}' in row['ours']
    row = _row(numbers, 'Fig 11a', 'numerically optimal gamma')
    assert row['verdict'] == 'reproduced'
    assert f'{5 - math.sqrt(13):.6f}' in row['ours']
    row = _row(numbers, 'Fig 10 right / text', 'eta_lim')
    assert f'{2 * (1 + math.sqrt(3)):.3f}' in row['ours']
    row = _row(numbers, 'Fig 13a / erratum 9', 'payload alone')
    assert row['verdict'] == 'differs'
    assert f'{0.002 / 0.05 * 180 / math.pi:.2f} deg linear' in row['ours']
    row = _row(numbers, 'Fig 11 (ours)', 'corrected Den Hartog')
    b_root = ((eta - 2 * mu) - math.sqrt((eta - 2 * mu) ** 2 - 4 * (1 - mu) * (2 - mu + eta))) \
        / (2 * (1 - mu))
    assert f'{b_root:.4f}' in row['ours'] and row['verdict'] == 'new'


@pytest.mark.slow
def test_the_spatial_sections_carry_their_verdicts(quick):
    out, numbers, _ = quick
    text = (out / 'beyond_the_paper.md').read_text()
    assert '## Wind from any heading' in text and '## Whirling' in text
    rows = {r['configuration']: r for r in numbers['sections']['directional']['data']['rows']}
    assert rows['one unit']['along'] < 0.8 < 0.99 < rows['one unit']['across']
    two = rows['two units']
    assert two['worst'] - two['best'] < 1e-6 and two['worst'] < 0.9
    assert rows['spherical']['worst'] < rows['two units']['worst']
    whirl = numbers['sections']['whirling']['data']
    assert set(whirl['onset']) == {'payload alone', 'one unit', 'two units'}
    for row in whirl['rows']:                  # the quick run is too short to grow a whirl
        assert row['force'] == 450.0 and 5.0 < row['along_deg'][0] < 80.0
        assert 0.0 <= row['lateral_ratio'][0] < 2.0


def test_command_rejects_bad_input(tmp_path, capsys):
    assert cli.command(tmp_path, sections=['fig99']) == 1
    assert 'ERROR' in capsys.readouterr().err
    target = tmp_path / 'a_file'
    target.write_text('x')
    assert cli.command(target, quick=True) == 1
    assert 'not a directory' in capsys.readouterr().err
