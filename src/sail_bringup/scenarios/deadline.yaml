name: deadline
description: "A turn under a deadline: 0.5 rad with the flywheel in at most 3000 s; the controller picks the least-energy sector angle that meets it"
model: multibody
with_flywheel: true
control_period_s: 1.0
goal:
  target: turn_angle
  turn_angle_rad: 0.5
  strategy: closed_loop
  sector_angle_rad: auto
  time_allowance_s: 3000
