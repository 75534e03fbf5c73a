"""refuel_baseline_node: the baseline docking controllers (ROS-free cores) and their node.

Controllers (each a :class:`refuel_core.records.Controller`: ``name``, ``reset``, ``step``):

* :class:`~refuel_baseline_node.pid.PidController` (``pid``): cascaded PID, selectable
  anti-windup (:class:`~refuel_baseline_node.pid.AntiWindup`, default clamping);
* :class:`~refuel_baseline_node.fuzzy_pid.FuzzyPidController` (``fuzzy_pid``): the same cascade
  with scikit-fuzzy gain scheduling of the outer gains (precomputed surfaces);
* :class:`~refuel_baseline_node.ndi.NdiController` (``ndi``): dynamic inversion of the NumPy
  6-DOF model, NDI or incremental NDI.

Around them: :mod:`~refuel_baseline_node.config` (node parameters ``BaselineNodeParams``,
``build_controller``), :mod:`~refuel_baseline_node.reference` (the closure reference and
tracking error), :mod:`~refuel_baseline_node.limits` (actuator limits, saturation monitor),
:mod:`~refuel_baseline_node.presets` (small scenarios for quick checks) and the node
(:mod:`~refuel_baseline_node.node`). Comparison, tuning and the crosswind case are studies in
``experiments/baselines/``.
"""
