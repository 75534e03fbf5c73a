# Tuned by: python -m refuel_baseline_node.tuning --controller pid --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/tuning/start.yaml --time-limit 30.0
# cost (mean J over seeds 1000..1005): start 5.8991 -> tuned 3.4650 after 32 evaluations
baseline_node:
  ros__parameters:
    pid:
      anti_windup: clamping
      derivative_tau_s: 0.05
      dt_s: 0.02
      gains:
        pitch_elevator:
          kd: 0.06653981113559296
          ki: 0.8756134924695218
          kp: 2.4045792781231126
        roll_aileron:
          kd: 0.36601004891129363
          ki: 0.2950535992157488
          kp: 3.381783315033874
        x_throttle:
          kd: 0.6510629173934511
          ki: 0.03384265462812502
          kp: 0.3176759022803371
        y_roll:
          kd: 0.14243639605294378
          ki: 0.0012465052583212084
          kp: 0.03786087329931983
        yaw_rudder:
          kd: 0.9793082460151882
          ki: 0.2
          kp: 2.6155872068918202
        z_pitch:
          kd: 0.04863875227063414
          ki: 0.005254982759898853
          kp: 0.023321521161738242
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
