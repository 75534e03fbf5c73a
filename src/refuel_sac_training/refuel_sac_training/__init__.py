"""refuel_sac_training: training of the SAC rendezvous policy that refuel_sac_node flies.

* :mod:`~refuel_sac_training.env`: the Gymnasium environment ``RendezvousEnv`` (JSBSim plant,
  guidance tracker, surrogate or full hose-drogue, composite reward);
* :mod:`~refuel_sac_training.train`: Stable-Baselines3 SAC or DDPG
  (``python -m refuel_sac_training.train``, ``refuel train``);
* :mod:`~refuel_sac_training.demonstrations`, :mod:`~refuel_sac_training.reference_guidance`:
  behaviour cloning and DAgger from a hand-written guidance law;
* :mod:`~refuel_sac_training.evaluate`: held-out evaluation of a policy file;
* :mod:`~refuel_sac_training.export`: an SB3 model to the NumPy policy file;
* :mod:`~refuel_sac_training.benchmarks`: the SAC figures of ``refuel bench``.

Inference (the policy file, its NumPy forward pass, the tracker, the node) is
``refuel_sac_node``, which imports none of torch, Stable-Baselines3 or Gymnasium.
"""
