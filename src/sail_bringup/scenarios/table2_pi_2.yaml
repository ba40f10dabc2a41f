name: table2_pi_2
description: "Paper Table 2, lambda = pi/2: turn 1 rad with the compensating flywheel, paper's open-loop profile (sector on until the sail rate reaches max_sail_rate_rad_s, then free turn)"
model: paper
with_flywheel: true
mode: lockstep
control_period_s: 0.1
parameters:
  sector_angle_rad: pi/2
goal:
  target: turn_angle
  turn_angle_rad: 1.0
  strategy: paper_open_loop
  sector_angle_rad: pi/2
