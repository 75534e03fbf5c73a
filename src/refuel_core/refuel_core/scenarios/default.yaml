# The main job: the paper's scenario (paper §5, Table 1): tanker level at 6000 m and 120 m/s,
# Burnham-Hallock wake (Gamma0 = 450 m^2/s, rc = 1.5 m) and Dryden turbulence sigma_w = 3.0 m/s,
# bow wave off as in the paper. Docking phase from the 10 m handover point.
scenario:
  ros__parameters:
    name: default
    seed: 0
    phase: docking
    control_period_s: 0.02
    time_limit_s: 40.0
    wind:
      wake_enabled: true
      turbulence_enabled: true
      turbulence:
        preset: paper
    bow_wave_enabled: false
    docking_start_tanker_m: [-10.0, 0.0, 0.0]
    start_spread_tanker_m: [0.3, 0.5, 0.5]
    docking_controller: ampc
