"""quad_util: the ROS 2 kit shared by the quadstack nodes (plant, controller, planner, recorder).

Modules (import them directly; this package imports nothing, so ``quad_util.cdr`` stays
importable without rclpy):
  ``config``    typed settings: dataclass fields with unit, range/choices and when a change applies
  ``params``    LiveParameters: config dataclasses as ROS parameters, validated and applied live
  ``qos``       every QoS profile the nodes use, defined once
  ``executor``  HotPathExecutor: a lockstep loop's hot subscriptions without executor overhead
  ``cdr``       readers of the loop's messages straight from their CDR bytes, ``read_raw``
  ``node``      ``run_node`` (the standard ``main``), ThrottledWarning
"""

#: Modules importable without rclpy or any ROS package.
CORE_MODULES = ('cdr', 'config')
