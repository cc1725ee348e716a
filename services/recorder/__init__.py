"""The recorder: every message on the bus into one MCAP file (docs/interfaces.md §4).

    writer.LogWriter   the MCAP layout (profile ros2, `/` + key channels, cdr, ros2msg schemas)
    core.Recorder      counts, validation and the flush policy over a LogWriter; no zenoh
    node               `wolfnav recorder`: the session, the queue, the loop, the signals
"""
