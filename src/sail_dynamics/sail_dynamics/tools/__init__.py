"""Command-line tools of sail_dynamics (no ROS)."""
