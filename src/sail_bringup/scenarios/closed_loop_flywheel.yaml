name: closed_loop_flywheel
description: "Closed loop, 3-D model with the compensating flywheel: turn 1 rad about OM and stop there"
model: multibody
with_flywheel: true
control_period_s: 1.0
controller:                  # the issue's tolerances: within 1e-3 rad, below 1e-5 rad/s
  arrive_tol_rad: 1.0e-3
  rate_tol_rad_s: 1.0e-5
  closed_loop_schedules: true  # decisions held while the law's rollout agrees (README, "Schedules")
goal:
  target: turn_angle
  turn_angle_rad: 1.0
  strategy: closed_loop
  sector_angle_rad: pi
