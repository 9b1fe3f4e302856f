"""``diagnostic_msgs/DiagnosticArray`` -> plain dicts, for tools that listen to /diagnostics."""

LEVEL_NAMES = {0: 'OK', 1: 'WARN', 2: 'ERROR', 3: 'STALE'}


def read_diagnostic_array(msg):
    """{status name: (level name, message, {key: value text})} of a DiagnosticArray."""
    return {status.name: (LEVEL_NAMES.get(int.from_bytes(status.level, 'little') if isinstance(status.level, bytes)
                                          else int(status.level), 'UNKNOWN'),
                          status.message, {kv.key: kv.value for kv in status.values})
            for status in msg.status}
