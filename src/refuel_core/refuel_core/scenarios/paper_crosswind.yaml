# The crosswind case of paper §5.3.2: the paper's scenario (wake + Dryden sigma_w = 3.0 m/s, bow
# wave off) with a transient crosswind superimposed at t = 12 s (refuel_core.wind.crosswind: our
# 1-cosine gust of 7.5 m/s peak over 3 s towards the tanker's left; the paper gives only the
# onset). The docking start is moved back to 16 m behind the drogue (our choice) so that at the
# planned 0.8 m/s closure the gust arrives in mid-approach, about 7 m out, not after the contact
# (from 10 m the probe would reach the drogue at about 13 s).
scenario:
  ros__parameters:
    name: paper_crosswind
    seed: 0
    phase: docking
    control_period_s: 0.02
    time_limit_s: 40.0
    wind:
      wake_enabled: true
      turbulence_enabled: true
      turbulence:
        preset: paper
      crosswind:
        enabled: true
        onset_s: 12.0
        peak_mps: 7.5
        rise_s: 1.5
        duration_s: 3.0
        direction_tanker_rad: 1.5707963267948966
    bow_wave_enabled: false
    docking_start_tanker_m: [-16.0, 0.0, 0.0]
    start_spread_tanker_m: [0.3, 0.5, 0.5]
    docking_controller: ampc
