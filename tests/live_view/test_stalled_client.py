"""A client that subscribes to everything and stops reading loses only its own messages: the
reading client beside it and the recorder get every chunk, the live view's own queue drops
nothing, and what the stalled client lost shows as gaps in what it reads once it resumes,
against what the live view says it offered it."""

import json

from diagnostic_msgs.msg import DiagnosticArray
from std_srvs.srv import Trigger

from lapping_sim.bag.replay import read_messages
from lapping_sim.ros import topics
from live_view_harness import Rig, start_client
from ros_run import Probe

CHUNKS = 800   # force messages the reading client reads: 8 s at 1x, some 20 MB offered, more
#                than the stalled client's socket buffers and its 256 queued messages hold
RUN_SECONDS = 300.0   # s: a hang detector


class Diagnostics:
    """The latest values of each status on /diagnostics, by status name."""

    def __init__(self, probe):
        self.latest = {}
        probe.node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS_TOPIC, self.take,
                                       topics.DIAGNOSTICS_QOS)

    def take(self, message):
        for status in message.status:
            self.latest[status.name] = {kv.key: kv.value for kv in status.values}

    def get(self, name, key):
        return self.latest.get(name, {}).get(key)


def test_a_stalled_client_loses_only_its_own_messages(tmp_path, npm):
    rig, bag = Rig(tmp_path), tmp_path / 'bag'
    probe = Probe('live_view_stall_test', domain_id=rig.domain)
    logs = [open(tmp_path / f'{name}.log', 'w') for name in ('stalled', 'reading')]
    try:
        diagnostics = Diagnostics(probe)
        rig.start('recorder', 'recorder', '-p', f'output:={bag}')
        rig.start('live_view', 'live_view', '-p', 'port:=0')   # client_backlog 256 each
        rig.start('simulator', 'simulator', '-p', 'wait_for_subscribers:=1')
        url = rig.live_view_url()
        stalled = start_client(npm, url, tmp_path / 'stalled.json', 'stall', 0, logs[0])
        assert probe.spin_until(lambda: diagnostics.get('live_view: server', 'clients_seen')
                                == '1', RUN_SECONDS), 'the stalled client never subscribed'
        reading = start_client(npm, url, tmp_path / 'reading.json', 'sequences', CHUNKS, logs[1])
        assert probe.spin_until(lambda: reading.poll() is not None, RUN_SECONDS)
        assert reading.wait() == 0, (tmp_path / 'reading.log').read_text()
        pause = probe.node.create_client(Trigger, topics.PAUSE_SERVICE)
        assert pause.wait_for_service(timeout_sec=30)
        answer = pause.call_async(Trigger.Request())
        assert probe.spin_until(answer.done, 30) and answer.result().success
        assert probe.spin_until(lambda: diagnostics.get('simulator: rig', 'paused') == 'True',
                                RUN_SECONDS)
        last = int(diagnostics.get('simulator: rig', 'sequence'))
        offered = {}
        relayed_force = f'relayed {topics.absolute(topics.FORCE_TOPIC)}'

        def relayed_all():   # the live view has relayed the last chunk: nothing more comes
            offered.update(diagnostics.latest.get('live_view: server', {}))
            return int(offered.get(relayed_force, 0)) >= last - 1

        assert probe.spin_until(relayed_all, RUN_SECONDS)
        if stalled.poll() is None:   # not disconnected by the server meanwhile
            stalled.stdin.write(f'{last}\n'.encode())
            stalled.stdin.flush()
        assert probe.spin_until(lambda: stalled.poll() is not None, RUN_SECONDS)
        assert stalled.wait() == 0, (tmp_path / 'stalled.log').read_text()
        codes = {name: rig.stop(name) for name in ('simulator', 'live_view', 'recorder')}
        assert codes == {'simulator': 0, 'live_view': 0, 'recorder': 0}, codes
    finally:
        rig.stop_all()
        probe.close()
        for log in logs:
            log.close()
    assert int(offered['queue_dropped']) == 0     # the live view's own queue kept up
    force = topics.absolute(topics.FORCE_TOPIC)
    read = [int(s) for s in json.loads((tmp_path / 'reading.json').read_text())['received'][force]]
    assert len(read) == CHUNKS and read == list(range(read[0], read[0] + CHUNKS))   # no gap
    recorded = [int(m.sequence) for _, _, m in read_messages(bag, {force})]
    assert recorded == list(range(1, last + 1))   # the recorder: every chunk published
    out = json.loads((tmp_path / 'stalled.json').read_text())
    got = [int(s) for s in out['received'][force]]
    # resumed, it reads the newest chunks with gaps where its queue dropped the oldest; or the
    # server cut it off (its control messages filled their queue) and it lost all after
    assert out['why'] in ('the last force message came', 'closed by the server while stalled')
    assert got == sorted(set(got)) and got[-1] == last or out['why'].startswith('closed')
    lost = (last - got[0] + 1) - len(got)
    assert lost > 0, f'the stalled client lost nothing of {len(got)} chunks'
    stalled_got = sum(len(v) for v in out['received'].values())
    assert int(offered['client 1 offered']) > stalled_got   # offered, lost from its own queue
