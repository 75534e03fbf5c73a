# Tuned by: python -m refuel_baseline_node.tuning --controller fuzzy_pid --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/tuning/start.yaml --pid-from src/refuel_baseline_node/config/tuning/pid.yaml --time-limit 30.0
# cost (mean J over seeds 1000..1005): start 18.0517 -> tuned 2.9399 after 32 evaluations
baseline_node:
  ros__parameters:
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
        span_ki: 0.44873068411718076
        span_kp: 0.8139416017346234
        table_points: 41
        universe_points: 101
      pid:
        anti_windup: clamping
        derivative_tau_s: 0.05
        dt_s: 0.02
        gains:
          pitch_elevator:
            kd: 0.11788465451513384
            ki: 0.49215741321957407
            kp: 2.8758797291919893
          roll_aileron:
            kd: 0.2296724787363524
            ki: 0.6578406811418853
            kp: 1.2919450265618346
          x_throttle:
            kd: 0.45526948607674866
            ki: 0.014693777427756658
            kp: 0.2161027683637915
          y_roll:
            kd: 0.19572766605882488
            ki: 0.001270611382805152
            kp: 0.023542404281599087
          yaw_rudder:
            kd: 0.4284104080706319
            ki: 0.2
            kp: 1.3440824009518242
          z_pitch:
            kd: 0.0383977564794919
            ki: 0.002270877793438227
            kp: 0.05442728283977527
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
