# Shape of the film: its deflection from the hub plane, sampled along the radius.
# Published by the plant. Quasi-static: the shape that balances the present moments
# (paper eqs 3-6 under the reflectivity torque, eqs 27-29 while the sail turns).

std_msgs/Header header            # stamp: simulated time; frame_id: "body" (the spinning hub + film)
#
# Bounds (sail_ros_common.validation): the three arrays of one length, at most 10000 samples
# (the plant sends 401); frame_id at most 255 characters.

uint8 CAUSE_NONE = 0              # no deflecting moment: the film is flat
uint8 CAUSE_REFLECTIVITY = 1      # the reflectivity torque deflects it (eqs 3-6)
uint8 CAUSE_TURN = 2              # the gyroscopic moment of a turn deflects it (eqs 26-29)
uint8 cause                       # one of CAUSE_*: which moment the shape below balances

float64[] radius_m                # sample radii, m, increasing, from hub_radius_m to film_radius_m
float64[] deflection_angle_rad    # phi(r) at each radius, rad (paper: phi); same length as radius_m
float64[] deflection_m            # out-of-plane offset of the film from the hub plane, m; same length

float64 edge_angle_rad            # phi at the film edge, rad (eq 6 or 29)
float64 edge_deflection_m         # offset of the film edge, m
float64 edge_deflection_ratio     # edge_deflection_m / film_radius_m, dimensionless (paper claims < 2e-4)
