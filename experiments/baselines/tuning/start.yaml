# The gains shipped before the current tuning (config/baseline_node.yaml at commit 34a5c36): the
# start point (--base-params-file) of every command in the headers of pid.yaml, ndi.yaml and
# fuzzy_pid.yaml here. Kept so that those commands reproduce their gains.
#
# baseline_node: which baseline flies the docking phase, and every baseline's parameters
# (refuel_baseline_node.config.BaselineNodeParams; descriptions, units and bounds in
# refuel_baseline_node/pid.py, fuzzy_pid.py and ndi.py). Closure profile (reference), actuator
# limits and the control period keep their code defaults (the AMPC's profile, paper Table 1,
# 50 Hz) and are not repeated here.
#
# Gains: tuned with one procedure and budget for every controller (refuel_baseline_node.tuning:
# seeded (1+4)-ES, 48 candidates, paper scenario, mission in-process runner, tuning seeds
# 1000..1007, disjoint from the evaluation seeds 0..49); the exact commands and costs are in the
# headers of config/tuning/*.yaml, copied here at full precision. Mean cost J, start -> tuned:
#   pid        8.209 -> 5.431   (from the code defaults)
#   ndi        7.737 -> 6.348   (from the code defaults)
#   fuzzy_pid  5.675 -> 4.993   (nominal PID from the tuned PID, spans from the code defaults)
baseline_node:
  ros__parameters:
    controller: pid
    pid:
      anti_windup: clamping
      tracking_time_s: 0.0
      derivative_tau_s: 0.05
      max_pitch_offset_rad: 0.15
      max_bank_rad: 0.35
      gains:
        x_throttle:
          kp: 0.32
          ki: 0.02275451856115797
          kd: 0.6334525271390273
        z_pitch:
          kp: 0.060637422293243114
          ki: 0.0029274445802886634
          kd: 0.026461313909485713
        y_roll:
          kp: 0.04089699685402971
          ki: 0.001029033285681384
          kd: 0.042792365724105
        pitch_elevator:
          kp: 1.8881681307653981
          ki: 1.3429378052489387
          kd: 0.11567240217925774
        roll_aileron:
          kp: 2.524275484051587
          ki: 0.6017583879724506
          kd: 0.1739823143944511
        yaw_rudder:
          kp: 3.8098338785488735
          ki: 0.2
          kd: 0.7172024876299012
    fuzzy_pid:
      pid:
        anti_windup: clamping
        tracking_time_s: 0.0
        derivative_tau_s: 0.05
        max_pitch_offset_rad: 0.15
        max_bank_rad: 0.35
        gains:
          x_throttle:
            kp: 0.29209454939185214
            ki: 0.020022570258717322
            kd: 0.6081906146721023
          z_pitch:
            kp: 0.1325048444171702
            ki: 0.002291247729841023
            kd: 0.0229727536064886
          y_roll:
            kp: 0.041976851379911924
            ki: 0.0012656858167877142
            kd: 0.03903337356114693
          pitch_elevator:
            kp: 1.7782554168629714
            ki: 1.6974444391595254
            kd: 0.12310523769516428
          roll_aileron:
            kp: 1.7476938035700824
            ki: 0.6424120913797678
            kd: 0.15893530767468933
          yaw_rudder:
            kp: 2.5578264784170144
            ki: 0.2
            kd: 0.8438481518880236
      fuzzy:
        error_scale_m:
        - 3.0
        - 1.0
        - 1.0
        rate_scale_mps:
        - 1.5
        - 1.0
        - 1.0
        span_kp: 0.3645840949834234
        span_ki: 0.9
        span_kd: 0.4854885625978152
    ndi:
      mode: ndi
      position_omega_radps:
      - 0.36906580650574916
      - 0.63490090520075
      - 0.6807384240677706
      position_zeta:
      - 1.2402592667647352
      - 0.5
      - 0.5
      position_ki:
      - 0.019140445140490122
      - 0.033177474900566196
      - 0.0304831622242375
      max_accel_mps2:
      - 1.5
      - 4.0
      - 4.0
      thrust_bandwidth_radps: 8.0
      max_delta_alpha_rad: 0.07
      max_bank_rad: 0.5
      k_phi: 2.1899219612467267
      k_alpha: 8.0042913956514
      k_beta: 2.370875891514701
      rate_bandwidth_radps:
      - 16.592744536469066
      - 10.252301038947959
      - 4.731109093164829
      rate_ki:
      - 4.0
      - 2.0
      - 1.0
      rate_integral_limit_radps2: 3.0
      indi_filter_tau_s: 0.04
