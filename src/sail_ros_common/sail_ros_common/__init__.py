"""The ROS glue every sail node shares: conversions, validation, QoS, diagnostics,
parameters, checkpoints and the uniform ``main()`` (:func:`sail_ros_common.node.run`).
No physics: the numbers come from :mod:`sail_core` and the packages' own cores."""
