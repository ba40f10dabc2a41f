# The sail's graph, in ros2 launch's YAML frontend.
#
#   ros2 launch sail_bringup sail.launch.yaml [NAME:=VALUE ...]   (a native ROS 2 Jazzy)
#   ./sail launch [NAME:=VALUE ...]                               (this workspace)
#
# Both read this file; ./sail run and the graph tests start the graph from it too, with
# the parameter files of the run. The subset of the launch YAML schema that ./sail
# reads is described in sail_bringup/launch_file.py.
launch:
  - arg: {name: namespace, default: "",
          description: "the vehicle's ROS namespace (its topics, nodes and /diagnostics names
            under it; /clock stays global). Several vehicles in one domain: one plant hosting
            them all (its sails parameter), see README"}
  - arg: {name: plant_params, default: "$(find-pkg-share sail_bringup)/config/plant.yaml",
          description: "the plant's parameter file"}
  - arg: {name: power_monitor_params,
          default: "$(find-pkg-share sail_bringup)/config/power_monitor.yaml",
          description: "the power monitor's parameter file"}
  - arg: {name: controller_params,
          default: "$(find-pkg-share sail_bringup)/config/controller.yaml",
          description: "the controller's parameter file"}
  - arg: {name: attitude_estimate, default: attitude_estimate,
          description: "the topic the controller reads an attitude estimate from (imu: the
            plant's body IMU)"}
  - arg: {name: markers, default: "true",
          description: "start the markers node (the sail in 3-D on /tf and sail_markers)"}
  - arg: {name: markers_params, default: "$(find-pkg-share sail_bringup)/config/markers.yaml",
          description: "the markers node's parameter file"}
  - arg: {name: record, default: "false",
          description: "start the recorder (a bag directory, and/or a live Foxglove server)"}
  - arg: {name: recorder_args, default: "--output recording.mcap",
          description: "the recorder's arguments: --output FILE.mcap, --live-port PORT"}

  # First started, last stopped: the recorder hears the whole run.
  - node:
      pkg: sail_tools
      exec: recorder
      name: recorder
      if: $(var record)
      args: $(var recorder_args)
  - node:
      pkg: sail_dynamics
      exec: plant
      name: plant
      namespace: $(var namespace)
      param:
        - from: $(var plant_params)
  - node:
      pkg: sail_controller
      exec: power_monitor
      name: power_monitor
      namespace: $(var namespace)
      param:
        - from: $(var power_monitor_params)
  - node:
      pkg: sail_controller
      exec: controller
      name: controller
      namespace: $(var namespace)
      param:
        - from: $(var controller_params)
      remap:
        - from: attitude_estimate
          to: $(var attitude_estimate)
  - node:
      pkg: sail_tools
      exec: markers
      name: sail_markers
      namespace: $(var namespace)
      if: $(var markers)
      param:
        - from: $(var markers_params)
