"""refuel_baseline_node: the baseline docking controllers (ROS-free cores) and their tools.

Controllers (each a :class:`refuel_core.records.Controller`: ``name``, ``reset``, ``step``):

* :class:`~refuel_baseline_node.pid.PidController` (``pid``): cascaded PID, selectable
  anti-windup (:class:`~refuel_baseline_node.pid.AntiWindup`, default clamping);
* :class:`~refuel_baseline_node.fuzzy_pid.FuzzyPidController` (``fuzzy_pid``): the same cascade
  with scikit-fuzzy gain scheduling of the outer gains (precomputed surfaces);
* :class:`~refuel_baseline_node.ndi.NdiController` (``ndi``): dynamic inversion of the NumPy
  6-DOF model, NDI or incremental NDI.

Tools: :mod:`~refuel_baseline_node.config` (node parameters, ``build_controller``),
:mod:`~refuel_baseline_node.campaign` (controllers from parameter sets, flown in parallel
through the shared mission runner :func:`refuel_mission.inprocess.run_docking`),
:mod:`~refuel_baseline_node.tuning` (``python -m refuel_baseline_node.tuning``),
:mod:`~refuel_baseline_node.compare` (``python -m refuel_baseline_node.compare``),
:mod:`~refuel_baseline_node.crosswind` (``python -m refuel_baseline_node.crosswind``, scenario
``paper_crosswind``).
Runs and metrics are the mission's own (:mod:`refuel_mission.inprocess`,
:mod:`refuel_evaluation.metrics`); the crosswind is a scenario option of the shared wind field.
"""
