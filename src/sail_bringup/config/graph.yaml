# The three nodes as separate processes, for the launcher:
#   ./sail launch                      (this file, as installed: share/sail_bringup/config)
#   ./sail launch path/to/GRAPH.yaml   (another graph file)
# It waits until all three are in the graph, passes SIGINT/SIGTERM on, and exits
# non-zero if any node dies. Parameter-file paths are relative to this file: all of
# them are installed beside it, so it works in any colcon install layout.
nodes:
  - package: sail_dynamics
    executable: plant
    name: plant
    params_files: [plant.yaml]
  - package: sail_controller
    executable: power_monitor
    name: power_monitor
    params_files: [power_monitor.yaml]
  - package: sail_controller
    executable: controller
    name: controller
    params_files: [controller.yaml]
