name: constellation
description: "Three sails in one domain: one plant hosts them (one /clock, lockstep across all), each sail's controller and power monitor in its namespace, each turning to its own target; each sail's turn equals its run alone"
# The graph's: one control period, one mode for every sail.
control_period_s: 1.0
controller:                  # every sail's: within 1e-3 rad, below 1e-5 rad/s
  arrive_tol_rad: 1.0e-3
  rate_tol_rad_s: 1.0e-5
sails:
  sail_a:                       # as closed_loop_paper.yaml
    model: paper
    with_flywheel: false
    goal:
      target: turn_angle
      turn_angle_rad: 1.0
      strategy: closed_loop
      sector_angle_rad: pi
  sail_b:                       # as deadline.yaml
    model: multibody
    with_flywheel: true
    goal:
      target: turn_angle
      turn_angle_rad: 0.5
      strategy: closed_loop
      sector_angle_rad: auto
      time_allowance_s: 3000
  sail_c:                       # a smaller turn, with a narrower sector
    model: paper
    with_flywheel: false
    goal:
      target: turn_angle
      turn_angle_rad: 0.4
      strategy: closed_loop
      sector_angle_rad: pi/2
max_wall_time_s: 900
