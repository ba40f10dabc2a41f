"""The logic of the flight software's nodes as plain classes: no rclpy, no messages.

- :class:`~.goal_supervisor.GoalSupervisor`: the controller node's Reorient goals;
- :class:`~.power_monitor.PowerMonitor`: the power monitor node's books.

Each is driven by numbers (simulated time in ns, the wall clock passed in, never read)
and answers with what the node must publish; the nodes only convert messages.
"""
