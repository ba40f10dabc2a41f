# The sail a plant simulates and how it runs, published once by the plant on sail_description
# (transient local: a node that joins later still gets it). One description of the sail for
# the graph: the controller takes its model of the sail from here, or compares its own with it.

std_msgs/Header header            # stamp: simulated time of publication; frame_id: ""
#
# Bounds (sail_ros_common.validation; past them the description is refused): each string
# at most 255 characters; at most 256 entries in parameter_names, each name once.

string model                      # plant model: "paper" or "multibody"
bool has_flywheel                 # true when the compensating flywheel is on board
string mode                       # "lockstep" (advances when commanded) or "realtime"
float64 control_period_s          # simulated time per control period, s, > 0
float64 speed_factor              # realtime: simulated seconds per wall second, > 0; lockstep: 0
string plant_run_id               # the plant's simulation, as in AppliedReflectivity
float64 max_schedule_s            # the longest schedule the plant accepts (a command's
                                  # next_command_at after its stamp), simulated s, >= 0;
                                  # 0: none (a controller commands every period)

string[] parameter_names          # every sail parameter (docs/parameters.md), in declaration order; <= 256
float64[] parameter_values        # their values, SI units as docs/parameters.md states; same length
                                  # as parameter_names
