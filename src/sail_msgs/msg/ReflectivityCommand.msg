# The reflectivity pattern to hold on the film, in the non-spinning frame N.
# The plant maps it every step onto the panels passing through it (phase-locked to the
# spin), so the control torque stays fixed in inertial space. A low-reflectivity sector
# centred at azimuth psi gives a torque along the in-plane direction at psi - pi/2.
#
# Published by the controller on reflectivity_cmd; echoed by the plant on
# reflectivity_applied with what it actually held over the period.

std_msgs/Header header            # stamp: simulated time at which the command takes effect (the start
                                  # of its control period in lockstep); frame_id: "despun" (frame N)

float64 center_azimuth_rad        # azimuth of the sector centre in N, from x_N towards y_N, rad; finite, taken mod 2*pi
float64 width_rad                 # total sector angle lambda, rad, in [0, 2*pi]; 0 = no sector (uniform film)
float64 reflectivity_inside       # reflectivity inside the sector, dimensionless, in [0, 1] (paper: N2)
float64 reflectivity_outside      # reflectivity of the rest of the film, dimensionless, in [0, 1] (paper: N1)

string source                     # fully qualified name of the node that issued the command, e.g.
                                  # "/controller"; the plant follows one source at a time. On
                                  # reflectivity_applied: the source of the pattern held, "" for the
                                  # plant's own safe pattern (watchdog, lapse, hold policy "safe")

builtin_interfaces/Time valid_until   # simulated time after which the command lapses, s; the plant's
                                      # watchdog then applies the safe (uniform) pattern. 0 = no limit

float64 switched_area_m2          # reflectivity_applied only: film area held away from its unpowered
                                  # (reflectivity_high) state, averaged over the period, m^2, >= 0.
                                  # On reflectivity_cmd: 0 (ignored)
float64 period_s                  # reflectivity_applied only: length of simulated time it was held, s, >= 0.
                                  # On reflectivity_cmd: 0 (ignored)
string plant_run_id               # reflectivity_applied only: identifies the plant's simulation (new at every
                                  # plant start; simulated time restarts with it). On reflectivity_cmd: ""
