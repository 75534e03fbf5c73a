# SAC rendezvous: environment, reward and guidance-tracker parameters (refuel_sac_node.config).
# Units in the names; every value here is the dataclass default, repeated for visibility.
sac_node:
  ros__parameters:
    decision_rate_hz: 5.0
    tracker_rate_hz: 50.0
    time_limit_s: 45.0
    target_filter_time_constant_s: 1.5
    start:
      behind_m: 50.0
      below_m: 10.0
      jitter_x_m: 5.0
      jitter_y_m: 5.0
      jitter_z_m: 3.0
      jitter_speed_mps: 1.0
      jitter_heading_rad: 0.008726646259971648
      formation: true
    gate:
      range_m: 10.0
      lateral_tol_m: 2.0
      vertical_tol_m: 2.0
      heading_tol_rad: 0.17453292519943295
      closure_min_mps: 0.0
      closure_max_mps: 5.0
      overrun_range_m: 4.0
    corridor:
      behind_max_m: 100.0
      ahead_max_m: 0.0
      half_width_m: 15.0
      below_max_m: 35.0
      above_max_m: 5.0
    reward:
      c1_per_m: 0.01
      c2: 0.1
      c3_per_rad: 10.0
      c4: 0.1
      r_safe: -100.0
      gate_bonus: 50.0
      progress_per_m: 1.0
      progress_cross_weight: 3.0
      shaping_gamma: 1.0
    action:
      psi_dot_max_radps: 0.05
      theta_dot_max_radps: 0.05
      accel_max_mps2: 1.5
