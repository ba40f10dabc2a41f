# Parameters of the power monitor node (ROS parameter-file format).
/**:   # any namespace, any node name: a node loads only its own file
  ros__parameters:
    use_sim_time: true
    switching_power_w_m2: 7.0      # w_s of eq (21), W/m^2
    power_budget_w: 10000.0        # above it: an ERROR diagnostic, W
