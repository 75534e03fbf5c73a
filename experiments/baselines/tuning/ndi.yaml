# Tuned by: python -m refuel_baseline_node.tuning --controller ndi --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/tuning/start.yaml --time-limit 30.0
# cost (mean J over seeds 1000..1005): start 5.6573 -> tuned 4.4648 after 32 evaluations
baseline_node:
  ros__parameters:
    ndi:
      dt_s: 0.02
      indi_filter_tau_s: 0.04
      k_alpha: 7.484511562964392
      k_beta: 2.139880136763741
      k_phi: 3.294591027378328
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
      - 0.01770836662674325
      - 0.018712532759672246
      - 0.019005099283771372
      position_omega_radps:
      - 0.3827529109875922
      - 0.7230150102133548
      - 0.8965724854299142
      position_zeta:
      - 0.9282641329606938
      - 0.4618936525977295
      - 0.64648450624134
      rate_bandwidth_radps:
      - 18.596391545083296
      - 12.876175223682592
      - 4.009203380693857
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
      thrust_bandwidth_radps: 6.203470500552603
