"""The recorder: ``ros2 run quad_bringup recorder -o run_bag`` writes a rosbag2 bag folder.

Modules: ``bag`` (BagRecording: the folder, metadata.yaml), ``mcap_writer`` (McapRecording:
the file, rosbag2's MCAP layout, summaries),
``status`` (RecorderStatus: the readiness protocol on /recorder/status), ``node`` (the
Recorder node, topic selection and QoS choice, the command line), ``sample``
(write_sample_recording: a recording made without a graph, for tests and benchmarks).
"""
