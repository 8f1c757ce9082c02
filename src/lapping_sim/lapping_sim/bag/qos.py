"""Offered QoS profiles as rosbag2 (metadata version 9) stores them, without rclpy.

A profile is a plain dict in rosbag2's key order::

    history: keep_last | keep_all | system_default | unknown
    depth: 100
    reliability: reliable | best_effort | system_default | best_available | unknown
    durability: volatile | transient_local | system_default | best_available | unknown
    deadline: {sec: 9223372036, nsec: 854775807}        # infinite
    lifespan: {sec: ..., nsec: ...}
    liveliness: automatic | manual_by_topic | system_default | best_available | unknown
    liveliness_lease_duration: {sec: ..., nsec: ...}
    avoid_ros_namespace_conventions: false

metadata.yaml holds the list of profiles as a YAML sequence; the MCAP channel
metadata ``offered_qos_profiles`` holds the same sequence dumped to a string.
Publishers' endpoint info often reports history ``unknown`` and depth 0 (DDS
does not advertise them); rosbag2 records what it is given, and so do we.
"""

import yaml

# rmw's numeric policy values (rclpy's enums carry the same numbers)
HISTORY = {0: 'system_default', 1: 'keep_last', 2: 'keep_all', 3: 'unknown'}
RELIABILITY = {0: 'system_default', 1: 'reliable', 2: 'best_effort', 3: 'unknown',
               4: 'best_available'}
DURABILITY = {0: 'system_default', 1: 'transient_local', 2: 'volatile', 3: 'unknown',
              4: 'best_available'}
LIVELINESS = {0: 'system_default', 1: 'automatic', 2: 'manual_by_node', 3: 'manual_by_topic',
              4: 'unknown', 5: 'best_available'}
INFINITE_NS = 2**63 - 1   # RMW_DURATION_INFINITE: {sec: 9223372036, nsec: 854775807}


def policy_name(value, names):
    """'keep_last' from an enum member (HistoryPolicy.KEEP_LAST), its number, or a name."""
    if isinstance(value, str):
        return value.lower()
    name = getattr(value, 'name', None)
    if isinstance(name, str):
        return name.lower()
    return names.get(int(value), 'unknown')


def duration_dict(value):
    """{sec, nsec} from nanoseconds, an object with .nanoseconds, or a {sec, nsec} dict."""
    if isinstance(value, dict):
        return {'sec': int(value['sec']), 'nsec': int(value['nsec'])}
    ns = int(getattr(value, 'nanoseconds', value))
    sec, nsec = divmod(ns, 10**9)
    return {'sec': sec, 'nsec': nsec}


def profile_dict(profile):
    """rosbag2's dict of a QoS profile (duck-typed: rclpy's QoSProfile, or anything alike)."""
    return {
        'history': policy_name(profile.history, HISTORY),
        'depth': int(profile.depth),
        'reliability': policy_name(profile.reliability, RELIABILITY),
        'durability': policy_name(profile.durability, DURABILITY),
        'deadline': duration_dict(profile.deadline),
        'lifespan': duration_dict(profile.lifespan),
        'liveliness': policy_name(profile.liveliness, LIVELINESS),
        'liveliness_lease_duration': duration_dict(profile.liveliness_lease_duration),
        'avoid_ros_namespace_conventions': bool(profile.avoid_ros_namespace_conventions),
    }


def default_profile(reliability='reliable', durability='volatile', depth=10):
    """A profile with rmw's defaults (infinite durations), e.g. for a writer-side test."""
    infinite = duration_dict(INFINITE_NS)
    return {'history': 'keep_last', 'depth': depth, 'reliability': reliability,
            'durability': durability, 'deadline': dict(infinite), 'lifespan': dict(infinite),
            'liveliness': 'automatic', 'liveliness_lease_duration': dict(infinite),
            'avoid_ros_namespace_conventions': False}


def profiles_yaml(profiles):
    """The channel-metadata string of a list of profile dicts ('' when there is none)."""
    if not profiles:
        return ''
    return yaml.safe_dump(list(profiles), default_flow_style=False, sort_keys=False)


def parse_profiles(text):
    """Inverse of :func:`profiles_yaml` (also accepts an already-parsed list)."""
    if not text:
        return []
    items = yaml.safe_load(text) if isinstance(text, str) else text
    return list(items or [])


def offered(endpoints):
    """(type, profile dicts, RIHS01 hash or '') of a topic's publishers, from endpoint infos
    like rclpy's TopicEndpointInfo; publishers of a type other than the first one's are left
    out."""
    type_name = endpoints[0].topic_type
    same = [e for e in endpoints if e.topic_type == type_name]
    type_hash = str(same[0].topic_type_hash)
    return (type_name, [profile_dict(e.qos_profile) for e in same],
            type_hash if type_hash.startswith('RIHS') else '')


def request_policies(profiles):
    """(reliability, durability) a recorder requests to match every offered profile, as
    rosbag2 does: reliable only if all publishers are, transient_local only if all are."""
    if not profiles:
        return 'reliable', 'volatile'
    reliable = all(p['reliability'] == 'reliable' for p in profiles)
    latched = all(p['durability'] == 'transient_local' for p in profiles)
    return ('reliable' if reliable else 'best_effort',
            'transient_local' if latched else 'volatile')
