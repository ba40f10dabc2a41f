# rosdep keys for the Python packages that the package.xml files name and that no
# distribution's rosdep database holds: pip packages, pinned in requirements/python.lock.
# A native ROS 2 user adds this file to rosdep once:
#   echo "yaml file://$PWD/rosdep.yaml" | sudo tee /etc/ros/rosdep/sources.list.d/50-sail.list
#   rosdep update && rosdep install --from-paths src --ignore-src -y
python3-mcap-pip:
  debian: {pip: {packages: [mcap]}}
  ubuntu: {pip: {packages: [mcap]}}
python3-mcap-ros2-support-pip:
  debian: {pip: {packages: [mcap-ros2-support]}}
  ubuntu: {pip: {packages: [mcap-ros2-support]}}
python3-foxglove-sdk-pip:
  debian: {pip: {packages: [foxglove-sdk]}}
  ubuntu: {pip: {packages: [foxglove-sdk]}}
python3-numba-pip:
  debian: {pip: {packages: [numba]}}
  ubuntu: {pip: {packages: [numba]}}
python3-distributed-pip:
  debian: {pip: {packages: [dask, distributed]}}
  ubuntu: {pip: {packages: [dask, distributed]}}
