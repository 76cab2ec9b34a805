format: floorbot-robot/1
name: floorbot
footprint: {length_m: 0.26, width_m: 0.18, centre_offset_x_m: 0.0}
height_m: 0.12
cleaning_width_m: 0.16
track_width_m: 0.15
wheel_speed_at_full_m_s: 0.3
motor_map: {M1: right, M2: right, M3: left, M4: left}
trim_pct: {left: 100, right: 100}
ramp_time_s: 0.425
max_duty: 1.0
watchdog_s: 0.25
servo: {min_deg: 0, max_deg: 180, centre_deg: 115, left_deg: 170, right_deg: 50, settle_s: 0.5}
# Measured on the simulated robot (seed 0) by `floorbot calibrate motion --sim --seed 0`:
# run it on your own robot (`floorbot calibrate motion --port PORT --camera N`) and keep
# its numbers here; dead reckoning rests on them (the seed robot has no encoders).
motion: {forward_m_s_at_full: 0.298, backward_m_s_at_full: 0.299, spin_left_rad_s_at_full: 2.847,
  spin_right_rad_s_at_full: 2.830, deadband_duty: 0.117, straight_curvature_rad_per_m: -0.0296,
  response_s: 0.074}
