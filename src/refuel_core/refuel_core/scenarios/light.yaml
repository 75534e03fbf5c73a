# The paper's scenario (wake, bow wave off, docking phase from the 10 m handover point) in
# MIL-F-8785C light turbulence at the tanker's altitude instead of the paper's sigma_w = 3.0 m/s:
# Dryden preset light = the probability-of-exceedance 1e-2 curve of MIL-F-8785C Figure 7
# (§3.7.2.2), interpolated at 6000 m: sigma_u = sigma_v = sigma_w = 1.13 m/s, scale lengths
# 1750 ft (533 m) (refuel_core.wind.dryden; docs/scenarios.md).
scenario:
  ros__parameters:
    name: light
    seed: 0
    phase: docking
    control_period_s: 0.02
    time_limit_s: 40.0
    wind:
      wake_enabled: true
      turbulence_enabled: true
      turbulence:
        preset: light
    bow_wave_enabled: false
    docking_start_tanker_m: [-10.0, 0.0, 0.0]
    start_spread_tanker_m: [0.3, 0.5, 0.5]
    docking_controller: ampc
