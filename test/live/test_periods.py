"""
Output periods of at least one tick of the loop (issue 25 item 5).

Every output leaves from the timer's tick (``1 / loop_rate``): a topic rate above
``loop_rate`` or a status period below one tick is refused by the consistency check, at the
start and for a change at run time, naming the value, the tick and what is allowed.
"""

from crane_absorber.errors import ParameterError
from crane_absorber.live import settings as live_settings
from crane_absorber.live.engine import LiveSim
import pytest


def consistent(**values):
    settings = live_settings.complete_settings(
        {name.replace('__', '.'): value for name, value in values.items()})
    return live_settings.check_consistency(settings)


def test_a_status_period_below_one_tick_is_refused():
    with pytest.raises(ParameterError) as caught:
        consistent(publish__status_period=1e-9)
    assert str(caught.value) == (
        'publish.status_period = 1e-09 is not allowed: expected 0 (off) or at least one tick '
        'of the loop, 1 / loop_rate = 0.01 s (loop_rate 100 Hz), up to 3600 s')
    consistent(publish__status_period=0.0)                     # off
    consistent(publish__status_period=0.01)                    # one tick
    consistent(publish__status_period=0.1, loop_rate=10.0, publish__rate=10.0,
               publish__position_rate=10.0)
    with pytest.raises(ParameterError, match=r'one tick of the loop, 1 / loop_rate = 0\.1 s'):
        consistent(publish__status_period=0.05, loop_rate=10.0, publish__rate=10.0,
                   publish__position_rate=10.0)


@pytest.mark.parametrize('name', live_settings.PUBLISH_RATES)
def test_a_rate_above_the_loop_rate_is_refused(name):
    values = {n.replace('.', '__'): 50.0 for n in live_settings.PUBLISH_RATES}
    consistent(loop_rate=50.0, **values)                       # one message a tick
    values[name.replace('.', '__')] = 51.0
    with pytest.raises(ParameterError) as caught:
        consistent(loop_rate=50.0, **values)
    assert caught.value.name == name and caught.value.value == 51.0
    assert 'at most loop_rate = 50 Hz (one message a tick of 0.02 s)' in str(caught.value)


def test_a_change_at_run_time_is_refused_and_changes_nothing():
    sim = LiveSim()
    with pytest.raises(ParameterError, match='publish.status_period = 1e-09'):
        sim.submit({'publish.status_period': 1e-9})
    assert sim.settings['publish.status_period'] == 5.0
    sim.submit({'publish.status_period': 0.5})
    sim.run(1)
    assert sim.settings['publish.status_period'] == 0.5
