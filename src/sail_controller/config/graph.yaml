# The three nodes as separate processes, for the launcher:
#   ./sail exec python -m sail_controller.tools.launch src/sail_controller/config/graph.yaml
# It waits until all three are in the graph, passes SIGINT/SIGTERM on, and exits
# non-zero if any node dies. Parameter-file paths are relative to this file.
nodes:
  - package: sail_dynamics
    executable: plant
    name: plant
    params_files: [../../sail_dynamics/config/plant.yaml]
  - package: sail_controller
    executable: power_monitor
    name: power_monitor
    params_files: [power_monitor.yaml]
  - package: sail_controller
    executable: controller
    name: controller
    params_files: [controller.yaml]
