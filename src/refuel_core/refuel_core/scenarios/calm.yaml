# Calm air: no wake, no turbulence. For debugging controllers and the graph.
scenario:
  ros__parameters:
    name: calm
    phase: docking
    time_limit_s: 40.0
    wind:
      wake_enabled: false
      turbulence_enabled: false
    start_spread_tanker_m: [0.0, 0.0, 0.0]
