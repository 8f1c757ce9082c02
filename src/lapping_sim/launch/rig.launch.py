"""`ros2 launch lapping_sim rig.launch.py`: the rig on a full ROS 2 install.

Starts simulator, analyser, recorder and scenario player (or, with controller:=true, the
example controller with the simulator in lockstep; with view:=true also the live view) as
launch_scripts/rig does, with the same start-up mechanism, which lives in the simulator: it
integrates only once its data topics each have wait_for_subscribers (2: analyser and
recorder) subscriptions that have acknowledged the first chunk, so the bag begins at
sequence 1 and the first verdict covers the first step (the live view subscribes to them
only once the rig has started). The launch ends when the scenario player (or the controller)
exits; a node exiting with an error ends it too, and the launch then exits non-zero. The
offline table and plots come from `ros2 run lapping_sim lapping-analyse <output>` after.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch.actions import DeclareLaunchArgument, RegisterEventHandler, Shutdown
from launch.conditions import IfCondition, UnlessCondition
from launch.event_handlers import OnProcessExit
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from launch import LaunchDescription

CONSUMERS = 2   # analyser and recorder on every data topic before the rig integrates


def fail_on_error(event, context):
    """launch sets a non-zero return code only when an event handler raises."""
    if event.returncode:
        raise RuntimeError(f'{event.action.name} exited with status {event.returncode}')


def generate_launch_description():
    config = os.path.join(get_package_share_directory('lapping_sim'), 'config')
    arg = LaunchConfiguration
    player = Node(package='lapping_sim', executable='scenario_player', output='screen',
                  condition=UnlessCondition(arg('controller')),
                  parameters=[{'schedule': arg('schedule'), 'step_duration': arg('step_duration')}])
    controller = Node(package='lapping_sim', executable='controller', output='screen',
                      condition=IfCondition(arg('controller')))
    live_view = Node(package='lapping_sim', executable='live_view', output='screen',
                     condition=IfCondition(arg('view')))
    return LaunchDescription([
        DeclareLaunchArgument('preset', default_value='paper-regimes',
                              description='rig preset: paper-regimes or paper-table'),
        DeclareLaunchArgument('schedule', default_value=os.path.join(config, 'paper-scenario.yaml'),
                              description='amplitude schedule YAML: steps of {amplitude: N m, '
                                          'duration: s}'),
        DeclareLaunchArgument('step_duration', default_value='0.0',
                              description="simulated seconds per step, overriding the "
                                          "schedule's (0: keep them)"),
        DeclareLaunchArgument('real_time_factor', default_value='1.0',
                              description='simulated seconds per wall second'),
        DeclareLaunchArgument('output', default_value='',
                              description='bag directory, must not exist (empty: '
                                          'rosbag2_<date>-<time>)'),
        DeclareLaunchArgument('controller', default_value='false',
                              description='true: the example controller searches the operating '
                                          'point (simulator in lockstep) instead of the schedule'),
        DeclareLaunchArgument('view', default_value='false',
                              description='true: also the live view, the rig in the Foxglove '
                                          'app at ws://127.0.0.1:8765'),
        Node(package='lapping_sim', executable='recorder', output='screen',
             parameters=[{'output': arg('output')}]),
        Node(package='lapping_sim', executable='analyser', output='screen',
             parameters=[{'preset': arg('preset')}]),
        Node(package='lapping_sim', executable='simulator', output='screen',
             parameters=[{'preset': arg('preset'), 'lockstep': arg('controller'),
                          'real_time_factor': arg('real_time_factor'),
                          'wait_for_subscribers': CONSUMERS}]),
        player,
        controller,
        live_view,
        RegisterEventHandler(OnProcessExit(target_action=player, on_exit=[
            Shutdown(reason='the scenario player is done')])),
        RegisterEventHandler(OnProcessExit(target_action=controller, on_exit=[
            Shutdown(reason='the controller is done')])),
        RegisterEventHandler(OnProcessExit(on_exit=fail_on_error)),
    ])
