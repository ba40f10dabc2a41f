# Electric energy spent holding film in its switched state (paper eq 21), published by the
# power monitor. Power is positive when consumed. Integrated exactly from the applied
# commands: piecewise constant in simulated time, independent of message rates.

std_msgs/Header header            # stamp: simulated time up to which energy is integrated; frame_id: ""

float64 power_w                   # power drawn by the pattern now in force, W, >= 0 (eq 21: w_s * switched area)
float64 energy_j                  # energy since the monitor's books began (kept across restarts), J, >= 0
float64 turn_energy_j             # energy since the current (or last) Reorient goal began, J, >= 0
float64 switched_area_m2          # film area now held switched, m^2, >= 0
float64 power_budget_w            # configured budget; power above it raises a diagnostic, W, > 0
float64 period_s                  # length of the applied period this report closes (stamped at its end), s:
                                  # one control period, or an interval of a schedule that held one pattern

# Whether the books can be believed. The monitor believes only the plant: the applied periods
# of the plant run announced on sail_description, each of the control period, at most the
# film's area, contiguous; a reader believes only the monitor's announced books session.
bool books_contested              # true: while this period was booked (or since the last report),
                                  # reflectivity_applied or sail_description had more than one writer,
                                  # so a forger's periods may be in the books; /diagnostics
                                  # (sail/power_monitor) names the topic and its writers
string books_session              # the books this report belongs to (energy_j counts from that
                                  # session's start; kept across restarts by the checkpoint); the
                                  # monitor announces it on energy_session (latched): readers take
                                  # energy only from the announced session; at most 64 characters
string plant_run_id               # the plant run whose period this report closes (its time line: the
                                  # stamps restart with a new run), as in AppliedReflectivity
