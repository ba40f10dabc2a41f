name: closed_loop_paper_flywheel
description: "Closed loop, paper model with the flywheel (eqs 22-40): turn 1 rad about the axis the sail turns about with its hub at rest, and stop there (the hub-tilt law, minimum time)"
model: paper
with_flywheel: true
control_period_s: 1.0
controller:                  # the issue's tolerances: within 1e-3 rad, below 1e-5 rad/s
  arrive_tol_rad: 1.0e-3
  rate_tol_rad_s: 1.0e-5
goal:
  target: turn_angle
  turn_angle_rad: 1.0
  strategy: closed_loop
  sector_angle_rad: pi
