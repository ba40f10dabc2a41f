# State of the spinning solar sail, published by the plant at every control period.
#
# Frames (see the README, "Frames"):
#   inertial  I: fixed; +z points from the sail to the sun by default.
#   body      B: fixed in the spinning hub + film; z_B is the spin axis and the film normal
#                on the sunlit side.
#   despun    N: z_N = z_B, but N does not spin: B is N rotated about z_N by spin_phase_rad.
# (The frame ids are defined once in sail_core/frames.py.)
# All vectors are expressed in I unless the name says otherwise.

std_msgs/Header header            # stamp: simulated time of this state; frame_id: "inertial"

string model                      # plant model: "paper" (reduced model of the paper) or "multibody"
bool has_flywheel                 # true when the compensating flywheel is on board

geometry_msgs/Quaternion q_despun_to_inertial   # attitude of N in I; unit norm
geometry_msgs/Vector3 omega_despun_rad_s        # angular velocity of N relative to I, in N, rad/s; z is 0 by construction

float64 spin_rate_rad_s           # rate of B relative to N about z_B, rad/s (paper: omega_s), > 0
float64 spin_phase_rad            # angle of x_B from x_N about z_N, rad, in [0, 2*pi)
float64 flywheel_rate_rad_s       # flywheel rate relative to B about z_B, rad/s; 0 without a flywheel

geometry_msgs/Vector3 momentum_hub_film_n_m_s   # angular momentum of hub + film about the centre of mass, in I, N*m*s
geometry_msgs/Vector3 momentum_flywheel_n_m_s   # angular momentum of the flywheel, in I, N*m*s; zero without a flywheel
geometry_msgs/Vector3 momentum_total_n_m_s      # sum of the two above, in I, N*m*s (paper: L_sail)

float64 sun_angle_rad             # angle between the sun line and z_B, rad, in [0, pi] (paper: theta)
float64 turned_angle_rad          # angle the spin axis has turned from its initial direction, rad, in [0, pi]

float64 film_edge_angle_rad       # film deflection angle at the outer edge, rad (paper eqs 6 / 29: phi(R_f))
float64 film_edge_deflection_m    # out-of-plane deflection of the film edge from the hub plane, m

# Bounds (sail_ros_common.validation): every string at most 255 characters (header.frame_id
# must be the frame named above); past that the message is refused, its length named.
