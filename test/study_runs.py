"""
Small runs of the studies shared by the execution tests, with their comparisons.

The same runs go in this process, on a LocalCluster and on a real cluster; the comparisons
are bit for bit, never a tolerance.
"""

from crane_absorber import cases
import numpy as np


def sweep_cranes():
    """Return three Case II cranes (three curves of a sweep) and their n grid."""
    build = cases.groups_builder('below')
    return ([build(mu=0.05, eta=eta, d1=0.02, d2=0.1, lam=0.04, n=1.0)
             for eta in (0.8, 1.0, 1.2)], np.linspace(0.8, 1.2, 5))


def assert_same_sweep(a, b):
    """Assert that two continuation sweeps are equal, bit for bit."""
    for name in ('frequency', 'up_payload', 'down_payload', 'up_absorber', 'down_absorber',
                 'up_spread', 'down_spread', 'linear_payload', 'linear_absorber', 'band',
                 'fine_frequency', 'fine_payload', 'fine_absorber'):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.jumps == b.jumps and a.labels == b.labels and a.backend == b.backend
    assert a.zones == b.zones


def monte_carlo_inputs():
    """Return two Case III cranes and a gust spectrum."""
    from crane_absorber.studies import broadband

    build = cases.groups_builder('tri_pendulum')
    cranes = [build(mu=mu, eta=10.0, gamma=1.39, d1=0.05, d2=0.04, f1=0.002, n=1.0)[0]
              for mu in (0.05, 0.1)]
    return cranes, broadband.DavenportGust(15.0, 10.0)


MC_FIELDS = ('payload_mean_square', 'absorber_mean_square', 'relative_mean_square',
             'payload_peak', 'absorber_peak', 'history', 'history_t')


def run_monte_carlo(**options):
    """Return a small Monte Carlo: 2 cranes x 2 scales x 5 realisations, 3 kept."""
    from crane_absorber.studies import broadband

    cranes, gust = monte_carlo_inputs()
    return broadband.monte_carlo(cranes, gust, duration=40.0, count=5, seed=11,
                                 scales=[1.0, 3.0], settle=4.0, keep_history=3, **options)


def assert_same_tree(a, b, path='chart'):
    """Assert that two nested dicts/lists of numbers are equal, every float exactly."""
    assert type(a) is type(b), path
    if isinstance(a, dict):
        assert list(a) == list(b), path
        for key in a:
            assert_same_tree(a[key], b[key], f'{path}/{key}')
    elif isinstance(a, (list, tuple)):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b)):
            assert_same_tree(u, v, f'{path}[{i}]')
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=path)
    elif isinstance(a, float):
        assert a == b or (a != a and b != b), f'{path}: {a!r} != {b!r}'
    else:
        assert a == b, path


def assert_same_chart(a, b):
    """Assert that two design charts are equal, bit for bit (their dictionaries)."""
    assert_same_tree(a.to_dict(), b.to_dict())


def run_design_chart(**options):
    """Return a 2 x 2 design chart over three cable lengths."""
    from crane_absorber.studies import design

    return design.design_chart(5000.0, [20.0, 30.0, 40.0], [300.0, 600.0], [2.0, 3.0],
                               **options)
