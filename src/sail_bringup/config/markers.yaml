# The markers node (sail_tools markers): the sail in 3-D on /tf and sail_markers.
# The film's geometry (film_radius_m, hub_radius_m, panel_count) takes the paper's
# defaults unless given here; ./sail run writes one of these per run, with the
# scenario's geometry and the goal's target axis.
sail_markers:
  ros__parameters:
    use_sim_time: true
    markers_period_s: 10.0
    tf_period_s: 1.0          # simulated s between two /tf (0: every state)
    target_axis: [0.0, 0.0, 0.0]
