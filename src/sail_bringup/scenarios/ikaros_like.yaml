name: ikaros_like
description: "IKAROS-like small sail: 14 m across, 1.5 rpm, no flywheel; 3-D model, closed-loop 0.1 rad turn of the spin axis"
# Geometry and spin after JAXA's IKAROS (2010): a 14 m sail on a ~1.6 m hub, spun at
# 1-2 rpm in cruise. Inertias are estimates (a 300 kg hub of radius 0.8 m, ~16 kg of
# membrane, tip masses), not flight values. As in the paper's model, the reflectivity of
# whole film sectors is switched; IKAROS's devices lined only the film's edge.
model: multibody
with_flywheel: false
control_period_s: 10.0
parameters:
  film_radius_m: 7.0
  hub_radius_m: 0.8
  film_areal_density_kg_m2: 0.012
  spin_rate_rad_s: 0.157        # 1.5 rpm
  inertia_spin_kg_m2: 700.0
  inertia_transverse_kg_m2: 400.0
  sail_inertia_kg_m2: 400.0
controller:                  # the issue's tolerances: within 1e-3 rad, below 1e-5 rad/s
  arrive_tol_rad: 1.0e-3
  rate_tol_rad_s: 1.0e-5
goal:
  target: turn_angle
  turn_angle_rad: 0.1
  strategy: closed_loop
  sector_angle_rad: pi
max_wall_time_s: 600
