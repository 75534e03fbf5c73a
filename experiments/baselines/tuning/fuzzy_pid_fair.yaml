# Tuned by: python -m experiments.baselines.tuning --controller fuzzy_pid --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/baseline_node.yaml --time-limit 30.0 --drogue-lead 0.5
# cost (mean J over seeds 1000..1005): start 4.1557 -> tuned 3.1310 after 32 evaluations
baseline_node:
  ros__parameters:
    drogue_estimate: filtered_predicted
    drogue_lead_s: 0.5
    fuzzy_pid:
      fuzzy:
        error_scale_m:
        - 3.0
        - 1.0
        - 1.0
        rate_scale_mps:
        - 1.5
        - 1.0
        - 1.0
        span_kd: 0.0
        span_ki: 0.2977433046650505
        span_kp: 0.7032281750371665
        table_points: 41
        universe_points: 101
      pid:
        anti_windup: clamping
        derivative_tau_s: 0.05
        dt_s: 0.02
        gains:
          pitch_elevator:
            kd: 0.09975264225886483
            ki: 0.29441835544260886
            kp: 3.2916409225575065
          roll_aileron:
            kd: 0.3366170397405462
            ki: 0.6636608996332432
            kp: 1.4610389245890743
          x_throttle:
            kd: 0.5173132696272807
            ki: 0.020771221741899035
            kp: 0.2609143646717644
          y_roll:
            kd: 0.22558011079790388
            ki: 0.001176057080148742
            kp: 0.012317604814813846
          yaw_rudder:
            kd: 0.48645599937648504
            ki: 0.2
            kp: 2.92553610599362
          z_pitch:
            kd: 0.0475711948987312
            ki: 0.0017572905659092185
            kp: 0.052977521311499506
        limits:
          surface_limit_rad: 0.4363323129985824
          surface_rate_limit_radps: 1.0471975511965976
        max_bank_rad: 0.35
        max_pitch_offset_rad: 0.15
        reference:
          accel_mps2: 0.5
          closure_enabled: true
          closure_speed_mps: 0.8
          tanker_track_rad: 0.0
        tracking_time_s: 0.0
