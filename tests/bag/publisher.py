"""A stand-in for the simulator in the recorder tests: publishes the rig's messages with
consecutive sequence numbers at a chosen rate, with the simulator's QoS.

    python publisher.py --rate 100 --count 300 [--forever] [--topics force,deflection,...]

It waits until every data publisher has a subscriber (the recorder discovered it), then
publishes; with --gate, as the simulator's start gate, every publisher waits for a
subscriber and sends its first message alone, held until it is acknowledged, so the
subscriber has matched it before the rest comes (a burst could otherwise overwrite what it
had not yet matched to receive). --rate 0 publishes as fast as it can. With --count it
prints 'publisher: all published', waits for the reliable publishers' acknowledgements (for
at most 10 s) and prints one JSON line
{"published": {topic: count}, "acknowledged": whether all were} before exiting.
header.stamp is the wall-clock time of publication. RegimeClassification is published
once, before the wait, on a transient_local publisher (as the analyser latches it).
"""

import argparse
import json
import math
import os
import sys
import time

from lapping_msgs.msg import LappingForce, MeshDeflection, PoincareSection, RegimeClassification
import rclpy
from rclpy.qos import ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64, String

from lapping_sim.ros.topics import CLOCK_QOS as CLOCK
from lapping_sim.ros.topics import COMMAND_QOS as COMMAND
from lapping_sim.ros.topics import DATA_QOS as DATA
from lapping_sim.ros.topics import REGIME_QOS as LATCHED

TOPICS = {   # short name: (topic, type, qos, waits for a subscriber)
    'force': ('/lapping/force', LappingForce, DATA, True),
    'deflection': ('/lapping/deflection', MeshDeflection, DATA, True),
    'poincare': ('/lapping/poincare', PoincareSection, DATA, True),
    'clock': ('/clock', Clock, CLOCK, False),
    'amplitude': ('/lapping/ultrasonic_amplitude', Float64, COMMAND, False),
    # a publisher of the wrong type on the rig's command topic
    'amplitude_string': ('/lapping/ultrasonic_amplitude', String, COMMAND, False),
    'regime': ('/lapping/regime', RegimeClassification, LATCHED, False),
}


def make_message(kind, sequence, now_ns, samples, frame_id):
    stamp = dict(sec=now_ns // 10**9, nanosec=now_ns % 10**9)
    wave = [math.sin(0.01 * (sequence * samples + k)) * 100.0 for k in range(samples)]
    if kind == 'force':
        m = LappingForce(sequence=sequence, sample_period=5e-5, ultrasonic_amplitude=10.0,
                         force=wave, peak_force=100.0, rms_force=70.7, drive_side_impacts=3)
    elif kind == 'deflection':
        m = MeshDeflection(sequence=sequence, sample_period=5e-5, deflection=wave,
                           deflection_rate=wave[::-1])
    elif kind == 'poincare':
        m = PoincareSection(sequence=sequence, strobe_period=1e-3, first_strobe_time=0.1,
                            x=wave[:7], x_dot=wave[:7], deflection=wave[:7],
                            deflection_rate=wave[:7])
    elif kind == 'clock':
        m = Clock()
        m.clock.sec, m.clock.nanosec = stamp['sec'], stamp['nanosec']
        return m
    elif kind == 'amplitude':
        return Float64(data=float(sequence))
    elif kind == 'amplitude_string':
        return String(data=f'not a command {sequence}')
    else:
        m = RegimeClassification(regime=RegimeClassification.REGIME_CHAOTIC,
                                 regime_name='chaotic', evidence='test publisher')
    m.header.stamp.sec, m.header.stamp.nanosec = stamp['sec'], stamp['nanosec']
    m.header.frame_id = frame_id
    return m


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--rate', type=float, default=100.0, help='messages per second per topic')
    parser.add_argument('--count', type=int, default=100, help='messages per topic')
    parser.add_argument('--forever', action='store_true', help='ignore --count, run until killed')
    parser.add_argument('--samples', type=int, default=200, help='float64 samples per chunk')
    parser.add_argument('--topics', default='force,deflection,poincare,clock,regime')
    parser.add_argument('--frame-id', default='lapping_rig')
    parser.add_argument('--wait-timeout', type=float, default=60.0)
    parser.add_argument('--go-file', help='once subscribed, print "publisher: ready" and '
                        'publish only when this file exists')
    parser.add_argument('--gate', action='store_true', help='wait for a subscriber of every '
                        'publisher and its acknowledgement of the first message')
    args = parser.parse_args()

    rclpy.init()
    node = rclpy.create_node('bag_test_publisher')
    kinds = [k for k in args.topics.split(',') if k]
    pubs = {k: node.create_publisher(TOPICS[k][1], TOPICS[k][0], TOPICS[k][2]) for k in kinds}
    if 'regime' in pubs:
        pubs['regime'].publish(make_message('regime', 1, time.time_ns(), 0, args.frame_id))
    # Matched on this side only: a message that reaches the subscriber before it has matched
    # this publisher is resent at the next heartbeat (reliable QoS), so it comes late, in order.
    deadline = time.monotonic() + args.wait_timeout
    while any((TOPICS[k][3] or args.gate) and p.get_subscription_count() == 0
              for k, p in pubs.items()):
        if time.monotonic() > deadline:
            print('publisher: no subscriber appeared', file=sys.stderr)
            return 2
        time.sleep(0.05)
    if args.go_file:
        print('publisher: ready', flush=True)
        while not os.path.exists(args.go_file):
            time.sleep(0.01)
    print('publisher: publishing', flush=True)

    counts = {TOPICS[k][0]: (1 if k == 'regime' else 0) for k in kinds}
    period, start, n = 1.0 / args.rate if args.rate > 0 else 0.0, time.monotonic(), 0
    try:
        while args.forever or n < args.count:
            n += 1
            now = time.time_ns()
            for k, pub in pubs.items():
                if k != 'regime':
                    pub.publish(make_message(k, n, now, args.samples, args.frame_id))
                    counts[TOPICS[k][0]] += 1
            if n == 1 and args.gate and not all(
                    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=args.wait_timeout))
                    for pub in pubs.values()):
                print('publisher: the first message was not acknowledged', file=sys.stderr)
                return 2
            delay = start + n * period - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        print('publisher: all published, waiting for acknowledgements', flush=True)
        acknowledged = all([pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
                            for k, pub in pubs.items()
                            if TOPICS[k][2].reliability == ReliabilityPolicy.RELIABLE])
    except KeyboardInterrupt:
        acknowledged = False
    print(json.dumps({'published': counts, 'acknowledged': acknowledged}), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
