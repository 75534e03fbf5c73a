# Adaptive MPC docking controller (refuel_ampc_node). Units in the names; refuel_ampc_node/params.py
# describes every parameter and its bounds; "(README)" below is the package README's design notes,
# and experiments/ampc/README.md holds the tuning runs that chose these values.
# Surface/throttle limits, trim and the probe tip come from the receiver's parameter source
# (refuel_sim_node.aircraft_params), never from this file.
ampc_node:
  ros__parameters:
    dt_s: 0.1                      # MPC period = prediction step; ticks at 50 Hz ramp between
    np_steps: 20                   # paper Table 1
    nc_steps: 5                    # paper Table 1
    observer_lambda: 0.9
    q_position: [4.0, 64.0, 64.0]     # lateral/vertical 64: stable with the successive linearisation (README)
    q_velocity: [8.0, 16.0, 16.0]   # closure speed 8, lateral/vertical tip velocity 16 (README, tuning seeds)
    q_body: [0.0, 0.05, 0.0, 10.0, 1.0, 10.0, 300.0, 50.0, 0.0, 0.0]
    r_increment: [50.0, 15.0, 50.0, 1.0]   # aileron 15: fewer breakaways; throttle 1 (README, tuning seeds)
    solver: clarabel
    solver_max_iterations: 50      # the deterministic limit of each QP
    solver_time_limit_s: 1.0       # wall-clock safety net only (README "Determinism")
    closure_speed_mps: 0.9            # centre of the plane-normal window once the drogue's surge adds (README)
    closure_accel_mps2: 0.5
    closure_gate_window_m: [6.0, 3.2]   # wait for alignment before the mode switch's 3 m guard range
    closure_gate_radius_m: 0.5
    reference_error_limit_m: [2.0, 2.0, 2.0]
    drogue_measured: false             # set from the scenario's sensing by the launch and the runners
    drogue_filter_gain: 0.02           # complementary filter of a measured drogue position (README "Sensing", tuning seeds)
    wave_off_range_m: 2.0              # go around when the probe is within 2 m and more than
    wave_off_radius_m: 0.4             # 0.4 m off the drogue's axis; back off to 3.2 m (README)
    wave_off_back_to_m: 3.2
    wave_off_speed_mps: 1.0
    wave_off_accel_mps2: 3.0
    wave_off_lookahead_s: 0.5          # judge the radial error 0.5 s ahead at its growth rate (README, tuning seeds 1000-1119)
    bank_feedforward: true             # coordinated-turn bank of the predicted drogue (README)
    ltv_points: 6                      # successive linearisation along the horizon (README)
    drogue_predictor: wind_arx         # drogue + measured wind, identified offline (README)
    drogue_increment_ar_x: [2.96013, -3.77119, 2.83608, -1.53301, 0.68742, -0.23528, 0.02727]
    drogue_increment_ar_y: [2.72621, -2.78266, 1.41404, -0.52916, 0.18115, 0.03404, -0.05571]
    drogue_increment_ar_z: [3.03823, -3.84568, 2.79081, -1.48570, 0.67864, -0.22649, 0.03002]
    drogue_ar_order: 4
    drogue_ar_forgetting: 0.99
    drogue_max_excursion_m: 5.0
    drogue_filter_tau_s: 0.3
    drogue_decay_s: 1.0
    discretisation: zoh            # measured better than the paper's Euler (README)
    throttle_rate_limit_per_s: 4.0   # full range in 0.25 s; the engine's own 1 s lag stays (README)
    use_measured_wind: true
    affine_model: true
    tanker_track_rad: 0.0
    handover_range_m: 10.0         # paper §5: the AMPC flies the last 10 m
    restart_arm_range_m: 12.0      # beyond handover + mode-switch hysteresis: restart on entry
