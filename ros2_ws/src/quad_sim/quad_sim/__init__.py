"""quad_sim: 6-DOF Newton-Euler quadrotor plant.

The pure core (``CORE_MODULES``) is plain numpy/scipy/pyyaml and never imports a ROS module;
the ROS node (``plant_node``) and its helpers are thin wrappers on top of it.
"""
from .disturbance import DisturbanceSchedule, Pulse, load_paper_schedule, load_schedule
from .dynamics import PlantConfig, Simulator, StepInfo, state_derivative
from .odometry import Odometer, OdometryModel, OdometryNoise
from .state import QuadState, WrenchCommand
from .vehicle import (Mixer, VehicleParams, allocation_matrix, hover_rotor_speed, hover_rotor_speeds,
                      load_vehicle, mix)

#: Modules importable without rclpy or any ROS package.
CORE_MODULES = ("state", "vehicle", "dynamics", "disturbance", "odometry", "paths")

__all__ = ["CORE_MODULES", "DisturbanceSchedule", "Mixer", "Odometer", "OdometryModel", "OdometryNoise",
           "PlantConfig", "Pulse", "QuadState",
           "Simulator", "StepInfo", "VehicleParams", "WrenchCommand", "allocation_matrix",
           "hover_rotor_speed", "hover_rotor_speeds", "load_paper_schedule", "load_schedule", "load_vehicle", "mix",
           "state_derivative"]
