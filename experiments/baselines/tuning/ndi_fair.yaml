# Tuned by: python -m experiments.baselines.tuning --controller ndi --seed 7 --budget 32 --tuning-seeds 6 --first-tuning-seed 1000 --scenario paper --workers 1 --base-params-file src/refuel_baseline_node/config/baseline_node.yaml --time-limit 30.0 --drogue-lead 0.5
# cost (mean J over seeds 1000..1005): start 5.6223 -> tuned 4.0143 after 32 evaluations
baseline_node:
  ros__parameters:
    drogue_estimate: filtered_predicted
    drogue_lead_s: 0.5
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
