"""/diagnostics of every node of the rig: one hardware_id, rows made into a DiagnosticArray."""

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from std_msgs.msg import Header

HARDWARE_ID = 'lapping_rig'   # every node of the rig reports under this hardware_id


def diagnostic_array(rows, stamp):
    """A DiagnosticArray of (name, level, message, {key: value}) rows, all under HARDWARE_ID."""
    return DiagnosticArray(header=Header(stamp=stamp), status=[DiagnosticStatus(
        level=bytes([level]), name=name, message=text, hardware_id=HARDWARE_ID,
        values=[KeyValue(key=k, value=str(v)) for k, v in values.items()])
        for name, level, text, values in rows])
