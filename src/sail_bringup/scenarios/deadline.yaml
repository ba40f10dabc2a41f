name: deadline
description: "A turn under a deadline: 0.5 rad with the flywheel in at most 3000 s; the controller picks the least-energy sector angle that meets it"
model: multibody
with_flywheel: true
control_period_s: 1.0
controller:                  # the issue's tolerances: within 1e-3 rad, below 1e-5 rad/s
  arrive_tol_rad: 1.0e-3
  rate_tol_rad_s: 1.0e-5
goal:
  target: turn_angle
  turn_angle_rad: 0.5
  strategy: closed_loop
  sector_angle_rad: auto
  time_allowance_s: 3000
