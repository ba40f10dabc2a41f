# Electric energy spent holding film in its switched state (paper eq 21), published by the
# power monitor. Power is positive when consumed. Integrated exactly from the applied
# commands: piecewise constant in simulated time, independent of message rates.

std_msgs/Header header            # stamp: simulated time up to which energy is integrated; frame_id: ""

float64 power_w                   # power drawn by the pattern now in force, W, >= 0 (eq 21: w_s * switched area)
float64 energy_j                  # energy since the monitor's books began (kept across restarts), J, >= 0
float64 turn_energy_j             # energy since the current (or last) Reorient goal began, J, >= 0
float64 switched_area_m2          # film area now held switched, m^2, >= 0
float64 power_budget_w            # configured budget; power above it raises a diagnostic, W, > 0
