"""What the live view tests share: Foxglove's npm client libraries installed outside the
repository, a rig (simulator, recorder, live view) on the test's own ROS domain, and the
client (client.js) run with node against the live view."""

import json
import os
from pathlib import Path
import re
import subprocess

from ros_run import domain_for, node_env, start_node, stop_process
from waiting import wait_until

HERE = Path(__file__).resolve().parent
# Foxglove's own client side, pinned: the protocol client, the .msg parser and the CDR reader.
NPM_PACKAGES = {'@foxglove/ws-protocol': '0.8.0', '@foxglove/rosmsg': '5.0.5',
                '@foxglove/rosmsg2-serialization': '3.1.0', 'ws': '8.23.0'}
NPM_TIMEOUT = 300.0   # s for npm install: a hang detector
URL_LINE = re.compile(r' on (ws://[0-9.]+:[0-9]+)')


def npm_dir():
    """A directory outside the repository holding NPM_PACKAGES (installed once, with npm,
    into LAPPING_NPM_DIR or ~/.cache/lapping_sim/live_view_npm); RuntimeError with npm's
    own error if they cannot be fetched."""
    root = Path(os.environ.get('LAPPING_NPM_DIR')
                or Path.home() / '.cache' / 'lapping_sim' / 'live_view_npm')
    root.mkdir(parents=True, exist_ok=True)
    manifest = json.dumps({'name': 'lapping-sim-live-view-test', 'private': True,
                           'dependencies': NPM_PACKAGES}, indent=2)
    package = root / 'package.json'
    installed = all((root / 'node_modules' / name / 'package.json').is_file()
                    for name in NPM_PACKAGES)
    if installed and package.is_file() and package.read_text() == manifest:
        return root
    package.write_text(manifest)
    done = subprocess.run(['npm', 'install', '--no-audit', '--no-fund', '--loglevel=error'],
                          cwd=root, capture_output=True, text=True, timeout=NPM_TIMEOUT)
    if done.returncode:
        raise RuntimeError(f'npm install of {", ".join(NPM_PACKAGES)} failed '
                           f'(status {done.returncode}): {done.stderr.strip()}')
    return root


class Rig:
    """Node processes on one domain, their logs in log_dir."""

    def __init__(self, log_dir, suite='live_view'):
        self.log_dir, self.domain = Path(log_dir), domain_for(suite)
        self.procs = {}

    def start(self, name, executable, *ros_args):
        log = open(self.log_dir / f'{name}.log', 'w')
        self.procs[name] = (start_node(executable, log, '-r', f'__node:={name}', *ros_args,
                                       domain_id=self.domain), log)
        return self.procs[name][0]

    def log(self, name):
        return (self.log_dir / f'{name}.log').read_text()

    def live_view_url(self, name='live_view'):
        found = []
        wait_until(lambda: found.append(URL_LINE.search(self.log(name))) or found[-1]
                   or self.procs[name][0].poll() is not None, 'the live view serving')
        assert found[-1], self.log(name)
        return found[-1].group(1)

    def stop(self, name):
        proc, log = self.procs.pop(name)
        code = stop_process(proc)
        log.close()
        return code

    def stop_all(self):
        return {name: self.stop(name) for name in list(self.procs)}


def start_client(npm, url, out, mode, want, log):
    """client.js under node, with NPM_PACKAGES from npm's node_modules."""
    env = dict(node_env(0), NODE_PATH=str(Path(npm) / 'node_modules'))
    return subprocess.Popen(['node', str(HERE / 'client.js'), url, str(out), mode, str(want)],
                            env=env, stdin=subprocess.PIPE, stdout=log, stderr=subprocess.STDOUT)
