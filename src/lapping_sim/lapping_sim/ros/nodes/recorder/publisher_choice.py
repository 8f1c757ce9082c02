"""Which publishers of a topic the recorder records: on the rig's own topics only those of
the rig's type (lapping_sim.interface.RIG_TOPIC_TYPES), elsewhere those of the first one's.
Plain Python (no rclpy): it reads the endpoint infos the node passes in."""

from __future__ import annotations

from typing import Any

from lapping_sim.interface import RIG_TOPIC_TYPES


def choose_publishers(topic: str, infos: list) -> tuple[list, dict[str, int]]:
    """(the publishers to record, {other type: publishers}) for a topic's endpoint infos:
    on the rig's own topics only the expected type counts; elsewhere the first one's."""
    if not infos:
        return [], {}
    wanted = RIG_TOPIC_TYPES.get(topic, infos[0].topic_type)
    taken = [i for i in infos if i.topic_type == wanted]
    others: dict[str, int] = {}
    for info in infos:
        if info.topic_type != wanted:
            others[info.topic_type] = others.get(info.topic_type, 0) + 1
    return taken, others


def take_publishers(reception: Any, topic: str, infos: list) -> tuple[list, list[str]]:
    """choose_publishers, with the others noted in a bag.stats.Reception: (the publishers to
    record, a warning for each type of the others not seen before on this topic)."""
    taken, others = choose_publishers(topic, infos)
    return taken, [f'{topic}: ignoring {count} publisher(s) of {type_name}, not the type '
                   f'recorded there' for type_name, count in others.items()
                   if reception.ignore(topic, type_name, count)]
