# The reflectivity pattern to hold on the film, in the despun frame N: published by the
# controller on reflectivity_cmd. The plant maps it every integration step onto the panels
# passing through it (phase-locked to the spin), so the control torque stays fixed in
# inertial space. A low-reflectivity sector centred at azimuth psi gives a torque along the
# in-plane direction at psi - pi/2. What the plant then held is sail_msgs/AppliedReflectivity.

std_msgs/Header header            # stamp: simulated time at which the command takes effect (the start
                                  # of its control period in lockstep); frame_id: "despun" (frame N)

float64 center_azimuth_rad        # azimuth of the sector centre in N, from x_N towards y_N, rad; finite, taken mod 2*pi
float64 width_rad                 # total sector angle lambda, rad, in [0, 2*pi]; 0 = no sector (uniform film)
float64 reflectivity_inside       # reflectivity inside the sector, dimensionless, in [0, 1] (paper: N2)
float64 reflectivity_outside      # reflectivity of the rest of the film, dimensionless, in [0, 1] (paper: N1)

string source                     # fully qualified name of the node that issued the command, e.g.
                                  # "/controller"; the plant follows one source at a time

builtin_interfaces/Time valid_until   # simulated time after which the command lapses; the plant then
                                      # holds the safe (uniform) pattern. 0 = no limit

builtin_interfaces/Time next_command_at   # a schedule: the plant holds this pattern period after period,
                                          # without waiting for a command, until this simulated time; a
                                          # lockstep plant then waits for the next command. 0 = one period
                                          # (the every-period rendezvous). Else after the stamp by a whole
                                          # number of control periods, at most the plant's max_schedule_s,
                                          # and its last period starting before a non-zero valid_until

# Bounds (sail_ros_common.validation): every string at most 255 characters (header.frame_id
# must be the frame named above); past that the message is refused, its length named.
