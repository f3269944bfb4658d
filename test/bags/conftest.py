"""
Fixtures shared by the analysis tests of the bag layer.

The bags are synthetic (test/synthetic_bag.py): sines of known amplitude and frequency, a
hoist ramp and a constant baseline, so every metric has an analytic value.
"""

from crane_absorber.bags import analysis
import pytest


@pytest.fixture(scope='module')
def crane_bag(tmp_path_factory):
    """Write a bag of the node's layout under the namespace /crane."""
    import synthetic_bag as syn
    path = tmp_path_factory.mktemp('bags') / 'crane_run'
    syn.write_bag(path, namespace='/crane')
    return path


@pytest.fixture(scope='module')
def result(crane_bag):
    """Return the analysis of ``crane_bag``."""
    return analysis.analyze_bag(crane_bag)
