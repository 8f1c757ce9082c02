from glob import glob
import os

from setuptools import find_packages, setup

package_name = 'lapping_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['presets/*.yaml', 'scenarios/*.yaml', 'ros/*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        (os.path.join('share', package_name, 'launch'), glob('launch/*.launch.py')),
        (os.path.join('share', package_name, 'config'),
         glob(os.path.join(package_name, 'presets', '*.yaml'))
         + glob(os.path.join(package_name, 'scenarios', '*.yaml'))),
        (os.path.join('share', package_name, 'foxglove'), glob('foxglove_layouts/*.json')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='lapping_sim maintainers',
    maintainer_email='maintainers@users.noreply.ultrasoniclapping.example',
    description='Emulator of an ultrasonic lapping rig for spiral bevel gears.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'lapping-sim = lapping_sim.cli.sim:main',
            'simulator = lapping_sim.ros.nodes.simulator.node:main',
            'analyser = lapping_sim.ros.nodes.analyser.node:main',
            'lapping-analyse = lapping_sim.cli.analyse:main',
            'recorder = lapping_sim.ros.nodes.recorder.node:main',
            'lapping-bag = lapping_sim.cli.bag:main',
            'scenario_player = lapping_sim.ros.nodes.scenario_player:main',
            'lapping-rig = lapping_sim.cli.rig:main',
            'controller = lapping_sim.ros.nodes.controller:main',
            'live_view = lapping_sim.ros.nodes.live_view.node:main',
        ],
    },
)
