name: external_estimator
description: "A turn that an external estimator closes: the controller steers on the noisy body IMU (sensor_msgs/Imu on attitude_estimate), not the plant's truth"
model: multibody
with_flywheel: true
control_period_s: 1.0
estimator: true
plant:
  imu_orientation_stddev_rad: 1.0e-5   # 1-sigma per axis, rad
  imu_rate_stddev_rad_s: 1.0e-8        # 1-sigma per axis, rad/s
  imu_seed: 7
controller:                  # the issue's tolerances: within 1e-3 rad, below 1e-5 rad/s
  arrive_tol_rad: 1.0e-3
  rate_tol_rad_s: 1.0e-5
goal:
  target: turn_angle
  turn_angle_rad: 0.5
  strategy: closed_loop
  sector_angle_rad: pi
