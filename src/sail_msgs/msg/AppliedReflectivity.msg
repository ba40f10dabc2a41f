# What the plant actually held on the film over one control period, published by the plant
# on reflectivity_applied: the pattern (in the despun frame N), the film area it held
# switched, and the period. The power monitor books eq (21) from these reports alone.

std_msgs/Header header            # stamp: simulated time at the start of the period; frame_id: "despun" (frame N)

float64 center_azimuth_rad        # azimuth of the sector centre in N, from x_N towards y_N, rad, finite
float64 width_rad                 # total sector angle lambda, rad, in [0, 2*pi]; 0 = no sector (uniform film)
float64 reflectivity_inside       # reflectivity inside the sector, dimensionless, in [0, 1]
float64 reflectivity_outside      # reflectivity of the rest of the film, dimensionless, in [0, 1]

string source                     # the command source whose pattern was held (e.g. "/controller");
                                  # "" for the plant's own safe pattern (watchdog, lapse, hold policy "safe")

float64 switched_area_m2          # film area held away from its unpowered (reflectivity_high) state, the
                                  # time-mean over the period of what the plant's model switched, m^2, >= 0
float64 period_s                  # length of simulated time the pattern was held, s, > 0
string plant_run_id               # identifies the plant's simulation (new at every plant start; simulated
                                  # time restarts with it)

# Bounds (sail_ros_common.validation): every string at most 255 characters (header.frame_id
# must be the frame named above); past that the message is refused, its length named.
