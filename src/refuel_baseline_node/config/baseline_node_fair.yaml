# The fair baselines' gains: each baseline retuned on the AMPC's drogue estimate
# (drogue_estimate: filtered_predicted, the drogue predicted drogue_lead_s = 0.5 s ahead) with
# the procedure and budget of config/baseline_node.yaml's gains (experiments/baselines/tuning.py:
# seeded (1+4)-ES, seed 7, 32 candidates after the start point, paper scenario with a 30 s
# time limit, tuning seeds 1000..1005), each started from the shipped gains of
# config/baseline_node.yaml. Read after that file by the registry's *_fair variants
# (refuel_mission.registry.VARIANTS); baseline_node alone does not fly them (the estimate is
# the AMPC package's: they fly in controller_node). The commands and costs, copied from
# experiments/baselines/tuning/*_fair.yaml:
#   Tuned by: python -m experiments.baselines.tuning --controller pid --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/baseline_node.yaml --time-limit 30.0 --drogue-lead 0.5
#   cost (mean J over seeds 1000..1005): start 4.5824 -> tuned 3.2840 after 32 evaluations
#   Tuned by: python -m experiments.baselines.tuning --controller fuzzy_pid --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/baseline_node.yaml --time-limit 30.0 --drogue-lead 0.5
#   cost (mean J over seeds 1000..1005): start 4.1557 -> tuned 3.1310 after 32 evaluations
#   Tuned by: python -m experiments.baselines.tuning --controller ndi --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/baseline_node.yaml --time-limit 30.0 --drogue-lead 0.5
#   cost (mean J over seeds 1000..1005): start 5.6223 -> tuned 4.0143 after 32 evaluations
# For comparison, the raw baselines at their shipped gains cost 3.312 (pid), 2.835
# (fuzzy_pid) and 4.478 (ndi) on the same seeds (experiments/baselines/results/fair_lead.md,
# lead 0).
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
    ndi:
      dt_s: 0.02
      indi_filter_tau_s: 0.04
      k_alpha: 6.647930139763727
      k_beta: 1.8590072491259022
      k_phi: 2.905971372226124
      limits:
        surface_limit_rad: 0.4363323129985824
        surface_rate_limit_radps: 1.0471975511965976
      max_accel_mps2:
      - 1.5
      - 4.0
      - 4.0
      max_bank_rad: 0.5
      max_delta_alpha_rad: 0.07
      mode: ndi
      position_ki:
      - 0.02184498519861617
      - 0.028365245055246135
      - 0.008011931848963398
      position_omega_radps:
      - 0.5617254674740536
      - 0.799829306638397
      - 1.121451278497331
      position_zeta:
      - 0.8382177677298149
      - 0.8012208231920483
      - 0.8561608049377025
      rate_bandwidth_radps:
      - 15.192113440836263
      - 11.090304549623779
      - 3.9307957500794815
      rate_integral_limit_radps2: 3.0
      rate_ki:
      - 4.0
      - 2.0
      - 1.0
      reference:
        accel_mps2: 0.5
        closure_enabled: true
        closure_speed_mps: 0.8
        tanker_track_rad: 0.0
      thrust_bandwidth_radps: 4.349000538580068
