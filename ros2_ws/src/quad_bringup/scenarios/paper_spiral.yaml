description: the paper's 3D spiral (3 turns, r = 5 m, 3 -> 10 m) with four torque pulses and model uncertainty
controller: ladrc
# One source of truth for the tracking experiment: the same file bench/bench_tracking.py flies.
tracking: tracking/paper_spiral.yaml
