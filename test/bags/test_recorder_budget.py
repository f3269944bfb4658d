"""The recorder's per-topic budget: a flood on a budgeted topic is stored at most at its rate."""

from crane_absorber import bags
from crane_absorber.bags.recorder import BUDGET_BYTES, BUDGET_MESSAGES, RecordBudget, Recorder
from crane_absorber.errors import BagOptionError
import pytest

pytest.importorskip('rclpy.serialization')
from rclpy.serialization import serialize_message  # noqa: E402
from std_msgs.msg import Float64, String  # noqa: E402

T0 = 1_700_000_000_000_000_000


class Clock:
    """A monotonic clock the test moves."""

    def __init__(self):
        self.now = 100.0

    def __call__(self):
        return self.now


def test_a_budget_admits_its_burst_then_its_rate_in_messages_and_bytes():
    clock = Clock()
    budget = RecordBudget(messages_per_s=10, bytes_per_s=1000, burst=1.0, clock=clock)
    assert [budget.admit(10) for _ in range(12)] == [True] * 10 + [False] * 2
    clock.now += 0.5                       # 5 messages back; the bytes full again (1000)
    assert [budget.admit(300) for _ in range(4)] == [True] * 3 + [False]     # the bytes
    assert [budget.admit(50) for _ in range(3)] == [True, True, False]       # the messages
    clock.now += 10.0                                # refilled to the burst, not beyond
    assert budget.has_room()
    assert budget.admit(1000) and not budget.admit(1)
    assert not budget.has_room()


@pytest.mark.parametrize('field', ['messages_per_s', 'bytes_per_s', 'burst'])
@pytest.mark.parametrize('value', [0, -1.0, float('nan'), float('inf'), True, '5'])
def test_a_budget_refuses_what_is_not_a_positive_rate(field, value):
    with pytest.raises(BagOptionError, match=field):
        RecordBudget(**{field: value})


def test_the_defaults_are_the_documented_budget():
    budget = RecordBudget()
    assert (budget.messages_per_s, budget.bytes_per_s, budget.burst) == (1000, 262144, 1.0)
    assert (BUDGET_MESSAGES, BUDGET_BYTES) == (1000, 256 * 1024)


def test_a_flood_on_a_budgeted_topic_is_stored_at_its_rate_and_telemetry_is_not(tmp_path):
    """10 s of a 1 kHz flood of 1 kB strings against a 2 kB/s budget, on a clock of the test."""
    clock = Clock()
    # A queue for the whole run: the loop posts far faster than a real node, and the writer
    # thread of a loaded machine must not decide what this test is about (the budget).
    recorder = Recorder(queue_size=25_000)
    recorder.add_topic('/tuning/mode', 'std_msgs/msg/String',
                       budget=RecordBudget(messages_per_s=100, bytes_per_s=2000, clock=clock))
    recorder.add_topic('/joint_states', 'std_msgs/msg/Float64')
    recorder.start(tmp_path, 'bag')
    command = String(data='x' * 1000)
    size = len(serialize_message(command))
    stored = 0
    for tick in range(10_000):
        clock.now += 0.001
        stamp = T0 + tick * 1_000_000
        stored += recorder.record('/tuning/mode', command, stamp)
        assert recorder.record('/joint_states', Float64(data=tick), stamp)
    stats = recorder.stop()
    assert stats.dropped == 0
    budget = 2000 * (10.0 + 1.0)                      # the rate over 10 s plus the burst
    assert stored * size <= budget
    assert stored >= (2000 * 10.0) // size            # and it is the budget, not less
    assert stats.budget_dropped == 10_000 - stored
    assert stats.budget_dropped_by_topic == (('/tuning/mode', 10_000 - stored),)
    with bags.open_bag(stats.path) as reader:
        counts = {name: info.message_count for name, info in reader.topics.items()}
    assert counts == {'/tuning/mode': stored, '/joint_states': 10_000}
