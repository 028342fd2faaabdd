# Default quadstack vehicle: a medium-size 450 mm-class quadrotor (about 1.5 kg, 10-inch props).
# Flat mapping read by quad_sim.vehicle.load_vehicle(); every key is a VehicleParams field, SI units.
# Rotor numbering / spin directions / sign conventions: see quad_sim/vehicle.py and README.md.
mass: 1.5                       # kg, nominal (what controllers use)
inertia: [0.0185, 0.0185, 0.0320]  # kg*m^2, principal moments Ixx, Iyy, Izz about body FLU axes
arm_length: 0.225               # m, centre of mass to rotor axis
thrust_coefficient: 1.2e-5      # N/(rad/s)^2, rotor thrust = k_f * w^2
drag_coefficient: 1.9e-7        # N*m/(rad/s)^2, rotor reaction torque = k_m * w^2
rotor_inertia: 6.0e-5           # kg*m^2, J_RP of one rotor + propeller (gyroscopic term)
rotor_speed_min: 100.0          # rad/s, armed idle speed
rotor_speed_max: 850.0          # rad/s
motor_time_constant: 0.03       # s, first-order lag of rotor speed toward its setpoint
linear_drag: [0.10, 0.10, 0.15] # N/(m/s), along body x, y, z (applied to body-frame velocity)
gravity: 9.81                   # m/s^2
rotor_layout: x                 # "x" (rotor 1 front-left) or "+" (rotor 1 front)
mass_scale: 1.0                 # true plant mass = mass * mass_scale (model uncertainty)
inertia_scale: 1.0              # true plant inertia = inertia * inertia_scale
motor_time_constant_scale: 1.0  # true plant rotor lag = motor_time_constant * scale
thrust_coefficient_scale: 1.0   # true plant k_f = thrust_coefficient * scale
drag_coefficient_scale: 1.0     # true plant k_m = drag_coefficient * scale
com_offset: [0.0, 0.0, 0.0]     # m, true centre of mass - geometric centre, body FLU
