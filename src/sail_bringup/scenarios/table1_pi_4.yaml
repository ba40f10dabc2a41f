name: table1_pi_4
description: "Paper Table 1, lambda = pi/4: turn 1 rad about OM without flywheel, paper's open-loop profile"
model: paper
with_flywheel: false
mode: lockstep
control_period_s: 0.1
parameters:
  sector_angle_rad: pi/4
goal:
  target: turn_angle
  turn_angle_rad: 1.0
  strategy: paper_open_loop
  sector_angle_rad: pi/4
