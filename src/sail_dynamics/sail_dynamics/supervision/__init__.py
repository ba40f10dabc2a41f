"""The plant node's decisions, ROS-free: which command is in force, and the plant's
health (:mod:`.command_arbiter`)."""
