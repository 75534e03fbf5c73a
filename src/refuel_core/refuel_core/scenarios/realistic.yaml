# The paper's scenario plus the receiver's bow wave pushing the drogue and the controllers seeing
# the drogue through a modest relative navigation (DESIGN §3; refuel_core.sensing).
scenario:
  ros__parameters:
    name: realistic
    phase: docking
    time_limit_s: 40.0
    wind:
      turbulence:
        preset: paper
    bow_wave_enabled: true
    sensing:
      preset: modest
    start_spread_tanker_m: [0.3, 0.5, 0.5]
