"""The README's tables of every node's parameters, generated from the specs the nodes declare,
so that they cannot drift: `python -m lapping_sim.ros.parameter_docs` prints them
(tests/params checks that README.md holds exactly this text)."""

from pathlib import Path

from lapping_sim.core.presets import DEFAULT_PRESET
from lapping_sim.ros.node_parameters import CONTROLLER, RECORDER, SCENARIO_PLAYER, analyser_specs
from lapping_sim.ros.parameters import markdown_table
from lapping_sim.ros.sim_params import NODE, rig_specs

FOOTNOTE = ('\\* also refused where, together with the other parameters, the constraint its '
            'description states (`ros2 param describe`) is not met.')


def node_specs():
    return {'simulator': NODE + rig_specs(DEFAULT_PRESET), 'analyser': analyser_specs({}),
            'recorder': RECORDER, 'scenario_player': SCENARIO_PLAYER, 'controller': CONTROLLER}


# Defaults that are files of the package (the scenario) show relative to it, not to this checkout.
PACKAGE_DIR = str(Path(__file__).resolve().parents[1])


def markdown() -> str:
    parts = [f'#### `{name}`\n\n{markdown_table(specs)}' for name, specs in node_specs().items()]
    return ('\n\n'.join(parts) + '\n\n' + FOOTNOTE).replace(PACKAGE_DIR, 'lapping_sim')


if __name__ == '__main__':
    print(markdown())
