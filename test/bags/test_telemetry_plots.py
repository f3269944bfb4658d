"""
Tests of the analysis figures (crane_absorber.plotting.telemetry), read from the Figures.

The bags are synthetic (test/synthetic_bag.py): on the spatial one the payload swings in the
vertical plane at 30 deg, its per-axis amplitudes are PAYLOAD_AMPLITUDE projected on x and
y and the baseline's are BASELINE_AXES, so every reduction a panel names has an analytic
value, and the one analyze prints must be the same.
"""

import contextlib
import io
import json
import math
import re
from types import SimpleNamespace

from crane_absorber.bags import analysis
import pytest

pytest.importorskip('rclpy.serialization')
pytest.importorskip('matplotlib')
from crane_absorber.plotting import telemetry as plots  # noqa: E402,I100
from crane_absorber.tools import analyze as analyze_tool  # noqa: E402,I100
import synthetic_bag as syn  # noqa: E402,I100

HEADING = 30.0


def run(*args):
    """Run ``analyze ARGS``; return (status, stdout, stderr)."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = analyze_tool.main([str(a) for a in args])
    return status, out.getvalue(), err.getvalue()


@pytest.fixture(scope='module')
def spatial_bag(tmp_path_factory):
    """Write a spatial bag: the payload swings at 30 deg, absorber_swing_lateral is 0."""
    path = tmp_path_factory.mktemp('plots') / 'spatial_run'
    syn.write_bag(path, heading=HEADING, duration=40.0)
    return path


@pytest.fixture(scope='module')
def spatial(spatial_bag):
    return analysis.analyze_bag(spatial_bag)


@pytest.fixture
def figures():
    """Collect the figures a test builds and close them afterwards."""
    built = []
    yield built
    for figure in built:
        plots.plt.close(figure)


def panel(figure, starts):
    """Return the one Axes of ``figure`` whose title starts with ``starts``."""
    found = [a for a in figure.axes if a.get_title(loc='left').startswith(starts)]
    assert len(found) == 1, [a.get_title(loc='left') for a in figure.axes]
    return found[0]


def line(axis, label):
    found = [ln for ln in axis.get_lines() if ln.get_label() == label]
    assert len(found) == 1, [ln.get_label() for ln in axis.get_lines()]
    return found[0]


def table_reductions(text):
    """``{axis or 'radius': (peak, mean, final)}`` as the analyze table prints them."""
    found = {}
    lines = text.splitlines()
    for k, row in enumerate(lines):
        match = re.match(r'\s+along (\w) \(.*\): peak ([\d.]+) %.*mean ([\d.]+) %.*final '
                         r'([\d.]+) %', row)
        if match:
            found[match.group(1)] = match.groups()[1:]
        if row.startswith('Reduction of the payload swing'):
            match = re.match(r'\s+peak ([\d.]+) %.*mean ([\d.]+) %.*final ([\d.]+) %',
                             lines[k + 1])
            found['radius'] = match.groups()
    return found


def title_percentages(title):
    match = re.search(r'peak ([\d.]+) %, mean ([\d.]+) %, final ([\d.]+) %', title)
    assert match, title
    return match.groups()


def test_each_axis_is_drawn_against_the_baseline_of_the_same_axis(spatial, spatial_bag,
                                                                  figures):
    figure = plots.build_time_series(spatial)
    figures.append(figure)
    status, out, _ = run(spatial_bag)
    assert status == 0
    printed = table_reductions(out)
    assert set(printed) == {'x', 'y', 'radius'}
    h = math.radians(HEADING)
    expected = {'x': 1 - syn.PAYLOAD_AMPLITUDE * math.cos(h) / syn.BASELINE_AXES[0],
                'y': 1 - syn.PAYLOAD_AMPLITUDE * math.sin(h) / syn.BASELINE_AXES[1],
                'radius': 1 - syn.PAYLOAD_AMPLITUDE / syn.BASELINE_AMPLITUDE}
    panels = {'x': ('payload_swing (along x)', syn.BASELINE_AXES[0]),
              'y': ('payload_swing_lateral (along y)', syn.BASELINE_AXES[1]),
              'radius': ('payload swing radius', syn.BASELINE_AMPLITUDE)}
    for name, (title, baseline) in panels.items():
        axis = panel(figure, title)
        shown = title_percentages(axis.get_title(loc='left'))
        assert shown == printed[name]
        assert float(shown[1]) == pytest.approx(100 * expected[name], abs=0.05)
        dashed = [ln for ln in axis.get_lines() if ln.get_linestyle() == '--']
        assert dashed and all(abs(ln.get_ydata()).max() == pytest.approx(baseline)
                              for ln in dashed)
    # the x panel's dashed line is the baseline along x, not its radius
    assert syn.BASELINE_AXES[0] != pytest.approx(syn.BASELINE_AMPLITUDE)
    reduction = spatial.axis_reductions['x']
    assert plots.reduction_text(reduction) in panel(figure, 'payload_swing (').get_title(
        loc='left')


def test_a_planar_payload_panel_names_the_reduction_analyze_prints(crane_bag, result,
                                                                   figures):
    figure = plots.build_time_series(result)
    figures.append(figure)
    _, out, _ = run(crane_bag)
    axis = panel(figure, 'payload_swing,')
    assert title_percentages(axis.get_title(loc='left')) == table_reductions(out)['radius']
    assert not result.axis_reductions


def test_every_body_and_axis_has_its_own_colour_in_every_figure(spatial, figures):
    series = plots.build_time_series(spatial)
    spectrum = plots.build_spectra(spatial)
    against_length = plots.build_amplitude_vs_length(spatial)
    figures.extend([series, spectrum, against_length])
    bodies = ('payload_swing', 'payload_swing_lateral', 'absorber_swing')
    in_series = {n: line(panel(series, n + ' ('), f'{n} angle').get_color() for n in bodies}
    in_spectrum = {n: line(spectrum.axes[0], plots._axis_name(spatial, spatial.body(n)))
                   .get_color() for n in bodies}
    in_length = {n: line(against_length.axes[0], plots._axis_name(spatial, spatial.body(n)))
                 .get_color() for n in bodies}
    assert len(set(in_series.values())) == len(bodies)
    assert in_series == in_spectrum == in_length


@pytest.mark.slow
def test_a_body_at_zero_throughout_gets_no_panel_and_no_curve(spatial, spatial_bag, figures,
                                                              tmp_path):
    assert spatial.body('absorber_swing_lateral').peak == 0.0
    for figure in (plots.build_time_series(spatial), plots.build_spectra(spatial),
                   plots.build_amplitude_vs_length(spatial)):
        figures.append(figure)
        texts = [a.get_title(loc='left') for a in figure.axes]
        texts += [ln.get_label() for a in figure.axes for ln in a.get_lines()]
        assert not any('absorber_swing_lateral' in t for t in texts)
    status, out, err = run(spatial_bag, '--plots', tmp_path / 'plots')
    assert status == 0
    assert 'Note: absorber_swing_lateral is 0 throughout' in err
    assert 'absorber_swing_lateral' in out            # the table still reports it


@pytest.mark.slow
def test_a_constant_cable_gets_no_amplitude_against_length_plot(tmp_path, figures):
    bag = tmp_path / 'still_cable'
    syn.write_bag(bag, duration=15.0)                  # the hoist ramp starts at 20 s
    result = analysis.analyze_bag(bag)
    assert result.hoist.length_min == result.hoist.length_max == syn.LENGTH_START
    assert plots.build_amplitude_vs_length(result) is None
    figure = plots.build_time_series(result)
    figures.append(figure)
    assert not [a for a in figure.axes if a.get_ylabel() == 'cable length (m)']
    assert 'cable length 10.000 m throughout' in figure._suptitle.get_text()
    status, _, err = run(bag, '--plots', tmp_path / 'plots')
    assert status == 0
    assert 'amplitude_vs_length.png not drawn: the cable length did not change' in err
    assert not (tmp_path / 'plots' / 'amplitude_vs_length.png').exists()
    assert (tmp_path / 'plots' / 'time_series.png').exists()
    ramp = tmp_path / 'ramp'
    syn.write_bag(ramp, duration=40.0)
    assert plots.build_amplitude_vs_length(analysis.analyze_bag(ramp)) is not None


def test_titles_name_the_bag_not_its_path(spatial, spatial_bag, figures):
    built = [plots.build_time_series(spatial), plots.build_spectra(spatial),
             plots.build_amplitude_vs_length(spatial), plots.build_orbit(spatial)]
    figures.extend(built)
    for figure in built:
        titles = [a.get_title(loc=loc) for a in figure.axes for loc in ('left', 'center')]
        if figure._suptitle is not None:
            titles.append(figure._suptitle.get_text())
        titles = [t for t in titles if t]
        assert any(t.startswith('spatial_run:') for t in titles), titles
        assert not any(str(spatial_bag.parent) in t for t in titles)
        assert max(len(t) for t in titles) < 100


def test_legends_sit_outside_the_data(spatial, figures):
    figure = plots.build_time_series(spatial)
    figures.append(figure)
    figure.canvas.draw()
    legends = [(a, a.get_legend()) for a in figure.axes if a.get_legend() is not None]
    assert len(legends) >= 4
    for axis, legend in legends:
        box = legend.get_window_extent()
        assert box.x0 >= axis.get_window_extent().x1      # right of the axes


def test_degrees_change_the_table_and_plots_not_json_or_csv(spatial, spatial_bag, tmp_path,
                                                            figures):
    status, rad_out, _ = run(spatial_bag, '--json', tmp_path / 'rad.json', '--csv',
                             tmp_path / 'rad_csv')
    assert status == 0
    status, deg_out, _ = run(spatial_bag, '--degrees', '--json', tmp_path / 'deg.json',
                             '--csv', tmp_path / 'deg_csv')
    assert status == 0
    assert 'Swing (rad;' in rad_out and 'Swing (deg;' in deg_out
    peak = spatial.body('payload').peak

    def payload_peak(text):
        row = next(r for r in text.splitlines() if r.startswith('payload_swing '))
        return float(row.split()[3])

    assert payload_peak(rad_out) == pytest.approx(peak, rel=1e-3)
    assert payload_peak(deg_out) == pytest.approx(math.degrees(peak), rel=1e-3)
    assert table_reductions(rad_out) == table_reductions(deg_out)    # ratios: no unit
    assert json.loads((tmp_path / 'rad.json').read_text()) == \
        json.loads((tmp_path / 'deg.json').read_text())
    assert json.loads((tmp_path / 'rad.json').read_text())['units']['angle'] == 'rad'
    for name in analysis.CSV_FILES:
        assert (tmp_path / 'rad_csv' / name).read_bytes() == \
            (tmp_path / 'deg_csv' / name).read_bytes()
    rad, deg = plots.build_time_series(spatial), plots.build_time_series(spatial, True)
    figures.extend([rad, deg])
    name = 'payload_swing (along x)'
    assert panel(rad, name).get_ylabel() == 'angle (rad)'
    assert panel(deg, name).get_ylabel() == 'angle (deg)'
    r, d = (line(panel(f, name), 'payload_swing angle').get_ydata() for f in (rad, deg))
    assert abs(d).max() == pytest.approx(math.degrees(abs(r).max()))


def mark_lines(figure):
    """Return the times of the vertical mark lines on the top data panel."""
    axis = figure.axes[1]
    return sorted(ln.get_xdata()[0] for ln in axis.get_lines()
                  if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1])


def test_commands_and_parameter_changes_are_marked_on_the_time_axis(spatial, figures):
    figure = plots.build_time_series(spatial)
    figures.append(figure)
    labels = [t.get_text() for t in figure.axes[0].texts]
    assert 'tuning/mode optimal' in labels and 'hoist_length 20' in labels
    assert mark_lines(figure) == pytest.approx([c[0] for c in syn.COMMANDS
                                                if c[0] <= spatial.duration])
    changes = [SimpleNamespace(t=12.0, node='/crane_absorber', name='absorber.damping',
                               value=200.0, kind='set')]
    with_changes = SimpleNamespace(**{**vars(spatial), 'parameter_changes': changes})
    with_changes.body = spatial.body
    figure = plots.build_time_series(with_changes)
    figures.append(figure)
    labels = [t.get_text() for t in figure.axes[0].texts]
    assert 'absorber.damping=200' in labels
    assert 12.0 in mark_lines(figure)


def test_a_flood_of_commands_is_grouped_into_a_bounded_number_of_marks(spatial, figures):
    flood = [SimpleNamespace(t=20.0 + 0.01 * k, topic='/hoist_length', type='', value=12.0)
             for k in range(500)]
    flood += [SimpleNamespace(t=float(t), topic='/tuning/mode', type='', value='optimal')
              for t in range(0, 40, 2)]
    crowded = SimpleNamespace(**{**vars(spatial), 'commands': flood})
    crowded.body = spatial.body
    figure = plots.build_time_series(crowded)
    figures.append(figure)
    labels = [t.get_text() for t in figure.axes[0].texts if t.get_position()[1] == 0.02]
    assert 1 <= len(labels) <= plots.MAX_MARKS
    assert any(re.match(r'hoist_length x\d+|\d+ commands', t) for t in labels)
    assert len(mark_lines(figure)) <= plots.MAX_MARKS
    assert plots.mark_groups([], 10.0) == []
