"""quad_control: interchangeable PID, LQR and LADRC quadrotor controllers (pure core).

Core modules (no ROS imports): ``base`` (Reference, Controller protocol, shared cascade),
``pid``, ``lqr``, ``ladrc``, ``registry``, ``references``, ``closed_loop``, ``scenario``.
The ROS node
(``controller_node``) wraps them.
"""
from .base import Controller, Reference
from .closed_loop import (FlightLog, PulseResponse, RecoveryBand, SensorNoise, TrackingMetrics,
                          error_metrics, fly, tracking_metrics)
from .references import Hover, PathReference, Spiral, SpiralConfig, Step
from .registry import CONTROLLERS, make_controller, parameter_table

__all__ = ["Controller", "Reference", "FlightLog", "PulseResponse", "RecoveryBand", "SensorNoise",
           "TrackingMetrics", "error_metrics", "fly", "tracking_metrics", "Hover", "PathReference", "Spiral",
           "SpiralConfig", "Step", "CONTROLLERS", "make_controller", "parameter_table"]
