"""The bag benchmark's synthetic messages are real LappingForce messages."""

from bag_bench import lapping_force_cdr
from lapping_sim.bag.cdr import header_sequence
from lapping_sim.bag.replay import typestore


def test_bench_message_is_a_real_lapping_force():
    data = lapping_force_cdr(7, [1.0, 2.5, -3.0], frame_id='abc', stamp_ns=3 * 10**9 + 5,
                             stats=(1.0, 2.0, 3.0, 4.0), impacts=(5, 6))
    m = typestore().deserialize_cdr(data, 'lapping_msgs/msg/LappingForce')
    assert (m.sequence, m.header.frame_id, m.header.stamp.sec, m.header.stamp.nanosec) == (
        7, 'abc', 3, 5)
    assert list(m.force) == [1.0, 2.5, -3.0] and m.max_deflection == 4.0
    assert (m.drive_side_impacts, m.back_side_impacts) == (5, 6)
    assert header_sequence(data) == 7
