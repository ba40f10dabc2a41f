# Parameters of the plant node, in the ROS parameter-file format:
#   ./sail node sail_dynamics plant --ros-args --params-file src/sail_bringup/config/plant.yaml
# Every sail parameter may appear here; names, units and ranges: docs/parameters.md.
/**:   # any namespace, any node name: a node loads only its own file
  ros__parameters:
    use_sim_time: true
    model: multibody          # paper | multibody
    with_flywheel: true
    mode: lockstep            # lockstep | realtime
    control_period_s: 0.1
    hold_policy: hold_last    # lockstep: what a late command is replaced by
    sector_angle_rad: 3.141592653589793
    initial_sun_angle_rad: 0.1
