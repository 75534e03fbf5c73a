# The whole approach of the paper (§5): SAC flies the rendezvous from the observation area
# (50 m behind and 10 m below the drogue), the mode switch hands over to the docking controller
# at 10 m. Paper scenario: wake plus Dryden turbulence sigma_w = 3.0 m/s, bow wave off.
scenario:
  ros__parameters:
    name: full
    phase: full
    time_limit_s: 90.0
    wind:
      turbulence:
        preset: paper
    bow_wave_enabled: false
    rendezvous_start_tanker_m: [-50.0, 0.0, -10.0]
    start_spread_tanker_m: [5.0, 5.0, 3.0]
    docking_controller: ampc
