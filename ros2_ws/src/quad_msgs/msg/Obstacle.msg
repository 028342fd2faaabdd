# A static obstacle of the planning map (paper Section 2.3), in the world frame (ENU, metres).

uint8 HEMISPHERE = 0            # dome of `radius` centred at `center` (center.z is its base)
uint8 CYLINDER = 1              # vertical cylinder of `radius` from center.z up to center.z + height,
                                # capped by a hemispherical dome ("dome-cylinder")

uint8 type
geometry_msgs/Point center
float64 radius                  # m
float64 height                  # m, cylinder body height (ignored for HEMISPHERE)
