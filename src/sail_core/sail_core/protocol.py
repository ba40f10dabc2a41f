"""Numbers of the graph's protocol that its writers and readers share. ROS-free."""

APPLIED_MAX_PERIODS = 1000
"""An AppliedReflectivity report covers at most this many control periods: a plant
reports the periods of a schedule that hold one pattern from one source as one interval
(eq 21 is piecewise constant), and the power monitor refuses a longer one."""
