"""The recorder: every message on the bus into a rosbag2 (Jazzy) MCAP bag (docs/interfaces.md §4).

    rosbag2           what rosbag2 writes around the messages: QoS text, type hash, metadata.yaml
    writer.LogWriter  the files: MCAP (profile ros2, `/` + key channels, cdr, ros2msg schemas), bag
                      folder, sidecar for payloads without a schema
    core.Recorder     counts, validation and the flush policy over a LogWriter; no zenoh
    node              `wolfnav recorder`: the session, the queue, the loop, the signals
"""
