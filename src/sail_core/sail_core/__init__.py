"""The ROS-free core shared by the simulation (``sail_dynamics``) and the flight software
(``sail_controller``): units, frames, attitude, the sail's parameters, the reflectivity
pattern, the optics of eqs (1) and (21), and the observation of the sail.

Plain Python and numpy: nothing here imports rclpy or a message package.
"""
