"""The rig's ROS interface as plain data: every topic and service name, and their types.

The one place a name is spelled. Names are as the nodes use them: relative ones resolve
in the node's namespace, absolute ones do not. Tools that see the whole graph (the
recorder, a bag, the lapping-rig monitor) know the rig's topics by their absolute names
(absolute()). ROS-free and importing nothing of the package, so every layer may use it:
the bag replay and the offline tools read it as it is, and lapping_sim.ros.topics
re-exports it beside the QoS profiles for the nodes.
"""

FORCE_TOPIC = 'lapping/force'
DEFLECTION_TOPIC = 'lapping/deflection'
POINCARE_TOPIC = 'lapping/poincare'
REGIME_TOPIC = 'lapping/regime'
COMMAND_TOPIC = 'lapping/ultrasonic_amplitude'
CLOCK_TOPIC = '/clock'
DIAGNOSTICS_TOPIC = '/diagnostics'
DATA_TOPICS = (FORCE_TOPIC, DEFLECTION_TOPIC, POINCARE_TOPIC)   # the simulator's chunks

PAUSE_SERVICE = 'lapping/pause'
RESUME_SERVICE = 'lapping/resume'
STEP_SERVICE = 'lapping/step'
RESET_SERVICE = 'lapping/reset'

# 'package/msg/Type' of each topic (in this order the recorder lists what it records).
TOPIC_TYPES = {
    FORCE_TOPIC: 'lapping_msgs/msg/LappingForce',
    DEFLECTION_TOPIC: 'lapping_msgs/msg/MeshDeflection',
    POINCARE_TOPIC: 'lapping_msgs/msg/PoincareSection',
    REGIME_TOPIC: 'lapping_msgs/msg/RegimeClassification',
    COMMAND_TOPIC: 'std_msgs/msg/Float64',
    CLOCK_TOPIC: 'rosgraph_msgs/msg/Clock',
    DIAGNOSTICS_TOPIC: 'diagnostic_msgs/msg/DiagnosticArray',
}
SERVICE_TYPES = {PAUSE_SERVICE: 'std_srvs/srv/Trigger', RESUME_SERVICE: 'std_srvs/srv/Trigger',
                 STEP_SERVICE: 'lapping_msgs/srv/Step', RESET_SERVICE: 'std_srvs/srv/Trigger'}


def absolute(name: str) -> str:
    """The name resolved in the root namespace, as the graph and a bag show it."""
    return name if name.startswith('/') else '/' + name


def short_type(type_name: str) -> str:
    """'package/Type', as --help writes a 'package/msg/Type' or 'package/srv/Type'."""
    package, _, name = type_name.split('/')
    return f'{package}/{name}'


# The rig's topics by their absolute names, with their types: what the recorder expects on
# each of them, whoever publishes first.
RIG_TOPIC_TYPES = {absolute(topic): type_name for topic, type_name in TOPIC_TYPES.items()}
RIG_DATA_TOPICS = tuple(absolute(topic) for topic in DATA_TOPICS)
