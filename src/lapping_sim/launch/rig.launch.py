"""`ros2 launch lapping_sim rig.launch.py`: the rig on a full ROS 2 install.

Starts simulator, analyser, recorder and scenario player, as launch_scripts/rig
does without ros2launch. Arguments: preset, schedule, step_duration,
real_time_factor, output (bag directory), controller (true: the example
controller in lockstep instead of the schedule). The offline table and plots
come from `ros2 run lapping_sim lapping-analyse <output>` afterwards.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.conditions import IfCondition, UnlessCondition
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    config = os.path.join(get_package_share_directory('lapping_sim'), 'config')
    arg = LaunchConfiguration
    controller = IfCondition(arg('controller'))
    return LaunchDescription([
        DeclareLaunchArgument('preset', default_value='paper-regimes'),
        DeclareLaunchArgument('schedule', default_value=os.path.join(config, 'paper-scenario.yaml')),
        DeclareLaunchArgument('step_duration', default_value='0.0'),
        DeclareLaunchArgument('real_time_factor', default_value='1.0'),
        DeclareLaunchArgument('output', default_value=''),
        DeclareLaunchArgument('controller', default_value='false'),
        Node(package='lapping_sim', executable='recorder', output='screen',
             parameters=[{'output': arg('output')}]),
        Node(package='lapping_sim', executable='analyser', output='screen',
             parameters=[{'preset': arg('preset')}]),
        Node(package='lapping_sim', executable='simulator', output='screen',
             parameters=[{'preset': arg('preset'), 'lockstep': arg('controller'),
                          'real_time_factor': arg('real_time_factor')}]),
        Node(package='lapping_sim', executable='scenario_player', output='screen',
             condition=UnlessCondition(arg('controller')),
             parameters=[{'schedule': arg('schedule'), 'step_duration': arg('step_duration')}]),
        Node(package='lapping_sim', executable='controller', output='screen', condition=controller),
    ])
