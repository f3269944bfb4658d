"""
Tests of how the report's figures are drawn (its --quick mode, every section).

Every figure is kept as matplotlib objects when it is saved: none has a 3-D axis; the panels
meant for comparison (Fig 12's six maps, the absorber and the payload columns of Figs 5 and
8) share one colour scale and label their contours; the linear curves of the sweeps are
drawn on at least 1000 frequencies.
"""

import io

from crane_absorber import plotting
from crane_absorber.report import cli
from crane_absorber.report import settings
import pytest

pytestmark = pytest.mark.slow


@pytest.fixture(scope='module')
def drawn(tmp_path_factory):
    """Return {figure file name: figure} of a quick run of every section."""
    kept = {}
    original = plotting.save

    def keep(figure, path, **kwargs):
        written = original(figure, path, **kwargs)    # laid out and drawn, then closed
        kept[written.name] = figure
        return written

    patch = pytest.MonkeyPatch()
    patch.setattr(plotting, 'save', keep)
    try:
        cli.build(tmp_path_factory.mktemp('figures'), settings.QUICK, stream=io.StringIO())
    finally:
        patch.undo()
    return kept


def _filled(axis):
    """Return the filled contour sets of an axis (its colour maps)."""
    return [c for c in axis.collections
            if getattr(c, 'filled', False) and getattr(c, 'norm', None) is not None
            and c.get_array() is not None and len(c.levels) > 2]


def test_no_report_figure_has_a_3d_axis(drawn):
    assert len(drawn) >= 16 and 'paper_fig12.png' in drawn
    for name, figure in drawn.items():
        assert all(axis.name != '3d' for axis in figure.axes), name


def test_fig12_maps_share_one_colour_scale_and_label_their_contours(drawn):
    panels = [axis for axis in drawn['paper_fig12.png'].axes if axis.get_title()]
    assert len(panels) >= 3              # linear (quick: no nonlinear) for eta 10, 15, 20
    scales = {(c.norm.vmin, c.norm.vmax) for axis in panels for c in _filled(axis)}
    assert len(scales) == 1
    for axis in panels:
        values = [float(t.get_text()) for t in axis.texts]
        assert values, axis.get_title()


@pytest.mark.parametrize('name', ['paper_fig05.png', 'paper_fig08.png'])
def test_the_columns_of_the_amplitude_maps_share_their_scale(drawn, name):
    panels = [axis for axis in drawn[name].axes if axis.get_title()]
    for body in ('absorber', 'payload'):
        scales = {(c.norm.vmin, c.norm.vmax) for axis in panels
                  if axis.get_title().startswith(body) for c in _filled(axis)}
        assert len(scales) == 1, body


@pytest.mark.parametrize('name', ['paper_fig04.png', 'paper_fig06.png', 'paper_fig11.png',
                                  'paper_fig13.png'])
def test_the_linear_curves_of_the_sweeps_are_fine(drawn, name):
    sizes = [len(line.get_xdata()) for axis in drawn[name].axes for line in axis.get_lines()]
    assert max(sizes) >= 1000, sizes
