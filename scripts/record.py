#!/usr/bin/env python3
"""Record ROS 2 topics to a rosbag2-compatible MCAP file:  python scripts/record.py -o run.mcap

Without --topics every topic of the graph is recorded as it appears (polled every 0.2 s).
SIGINT/SIGTERM finalise the file. See quadstack/recorder.py for the format and the readiness
topic (/recorder/status).
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from quadstack.recorder import main  # noqa: E402

if __name__ == '__main__':
    sys.exit(main())
