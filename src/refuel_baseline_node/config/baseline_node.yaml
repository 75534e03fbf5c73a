# baseline_node: which baseline flies the docking phase, and every baseline's parameters
# (refuel_baseline_node.config.BaselineNodeParams; descriptions, units and bounds in
# refuel_baseline_node/pid.py, fuzzy_pid.py and ndi.py). Closure profile (reference), actuator
# limits, the control period and the fuzzy grids keep their code defaults (the planned closure
# profile of refuel_core.closure shared with the AMPC, paper Table 1 limits, 50 Hz) and are not
# repeated here.
#
# Gains: tuned with one procedure and budget for every controller (the study
# experiments/baselines/tuning.py: seeded (1+4)-ES, seed 7, 32 candidates after the start point,
# paper scenario with a 30 s time limit, shared mission runner, tuning seeds 1000..1005, disjoint
# from the evaluation seeds 0..49), each started from the previously shipped gains
# (experiments/baselines/tuning/start.yaml), which re-centres the log boxes [g/4, 4 g] past the
# edges the earlier search had stopped at; the fuzzy PID's nominal PID starts from the newly
# tuned PID (--pid-from). Exact commands and costs are in the headers of
# experiments/baselines/tuning/*.yaml (one command each, about 4 to 7 min on one shared core);
# the values are copied here at full precision. Mean cost J over the tuning seeds:
#   pid        cost (mean J over seeds 1000..1005): start 5.8991 -> tuned 3.4650 after 32 evaluations
#   ndi        cost (mean J over seeds 1000..1005): start 5.6573 -> tuned 4.4648 after 32 evaluations
#   fuzzy_pid  cost (mean J over seeds 1000..1005): start 18.0517 -> tuned 2.9399 after 32 evaluations
# fuzzy_pid's span_kd went to 0 (no scheduling of kd), the natural end of its box. ndi flies
# mode ndi; the incremental option (mode indi) is not tuned, and with these rate bandwidths its
# filtered increments diverge in calm air (tests/test_baseline_ndi.py).
#
# engagement: a baseline flying behind the SAC rendezvous (a whole mission) stands by, sending
# the plant's own command, while it is (or since it was) beyond restart_arm_range_m, and restarts
# from the state at its entry into handover_range_m (refuel_baseline_node/engagement.py), as the
# AMPC does with its restart_arm_range_m. The ranges are the mode switch's handover (10 m) and
# hand-back (10 m + 2 m hysteresis) ranges. enabled is set by the mission plan (true in a whole
# mission, false for the docking phase alone), so a docking-phase run flies as before.
baseline_node:
  ros__parameters:
    controller: pid
    engagement:
      enabled: false
      handover_range_m: 10.0
      restart_arm_range_m: 12.0
    pid:
      anti_windup: clamping
      derivative_tau_s: 0.05
      gains:
        pitch_elevator:
          kd: 0.06653981113559296
          ki: 0.8756134924695218
          kp: 2.4045792781231126
        roll_aileron:
          kd: 0.36601004891129363
          ki: 0.2950535992157488
          kp: 3.381783315033874
        x_throttle:
          kd: 0.6510629173934511
          ki: 0.03384265462812502
          kp: 0.3176759022803371
        y_roll:
          kd: 0.14243639605294378
          ki: 0.0012465052583212084
          kp: 0.03786087329931983
        yaw_rudder:
          kd: 0.9793082460151882
          ki: 0.2
          kp: 2.6155872068918202
        z_pitch:
          kd: 0.04863875227063414
          ki: 0.005254982759898853
          kp: 0.023321521161738242
      max_bank_rad: 0.35
      max_pitch_offset_rad: 0.15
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
        span_ki: 0.44873068411718076
        span_kp: 0.8139416017346234
      pid:
        anti_windup: clamping
        derivative_tau_s: 0.05
        gains:
          pitch_elevator:
            kd: 0.11788465451513384
            ki: 0.49215741321957407
            kp: 2.8758797291919893
          roll_aileron:
            kd: 0.2296724787363524
            ki: 0.6578406811418853
            kp: 1.2919450265618346
          x_throttle:
            kd: 0.45526948607674866
            ki: 0.014693777427756658
            kp: 0.2161027683637915
          y_roll:
            kd: 0.19572766605882488
            ki: 0.001270611382805152
            kp: 0.023542404281599087
          yaw_rudder:
            kd: 0.4284104080706319
            ki: 0.2
            kp: 1.3440824009518242
          z_pitch:
            kd: 0.0383977564794919
            ki: 0.002270877793438227
            kp: 0.05442728283977527
        max_bank_rad: 0.35
        max_pitch_offset_rad: 0.15
        tracking_time_s: 0.0
    ndi:
      indi_filter_tau_s: 0.04
      k_alpha: 7.484511562964392
      k_beta: 2.139880136763741
      k_phi: 3.294591027378328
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
      thrust_bandwidth_radps: 6.203470500552603
