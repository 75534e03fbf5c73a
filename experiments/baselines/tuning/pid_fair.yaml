# Tuned by: python -m experiments.baselines.tuning --controller pid --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/baseline_node.yaml --time-limit 30.0 --drogue-lead 0.5
# cost (mean J over seeds 1000..1005): start 4.5824 -> tuned 3.2840 after 32 evaluations
baseline_node:
  ros__parameters:
    drogue_estimate: filtered_predicted
    drogue_lead_s: 0.5
    pid:
      anti_windup: clamping
      derivative_tau_s: 0.05
      dt_s: 0.02
      gains:
        pitch_elevator:
          kd: 0.05561324911379216
          ki: 0.5367951128041923
          kp: 2.8516979164793046
        roll_aileron:
          kd: 0.454003568342439
          ki: 0.16429335456311284
          kp: 3.3835249159495184
        x_throttle:
          kd: 0.3860019082987102
          ki: 0.07341512027999568
          kp: 0.33092304341712425
        y_roll:
          kd: 0.15617295609356538
          ki: 0.0011270609456503465
          kp: 0.05204970320746593
        yaw_rudder:
          kd: 1.4531015788093495
          ki: 0.2
          kp: 1.8908141199912787
        z_pitch:
          kd: 0.07532851973138774
          ki: 0.005606363313397752
          kp: 0.018454267004887937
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
