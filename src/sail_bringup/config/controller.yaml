# Parameters of the controller node (ROS parameter-file format). The sail-model
# parameters use the plant's names and units (docs/parameters.md).
/**:   # any namespace, any node name: a node loads only its own file
  ros__parameters:
    use_sim_time: true
    control_period_s: 0.1          # must equal the plant's
    attitude_source: truth         # truth | estimate (remap attitude_estimate to your Imu topic)
    model_source: plant            # plant: the model of the sail from the plant's sail_description
    arrive_tol_rad: 0.002
    rate_tol_rad_s: 2.0e-5
    command_valid_for_s: 5.0
