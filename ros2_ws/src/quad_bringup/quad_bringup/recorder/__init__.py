"""The MCAP recorder: ``ros2 run quad_bringup recorder -o run.mcap``.

Modules: ``mcap_writer`` (McapRecording: the file, rosbag2's MCAP layout, summaries),
``status`` (RecorderStatus: the readiness protocol on /recorder/status), ``node`` (the
Recorder node, topic selection and QoS choice, the command line), ``sample``
(write_sample_recording: a recording made without a graph, for tests and benchmarks).
"""
