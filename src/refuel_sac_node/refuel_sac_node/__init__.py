"""refuel_sac_node: the SAC rendezvous as it flies (inference only).

The shipped policy and its NumPy forward pass (:mod:`~refuel_sac_node.policy`), the guidance
tracker (:mod:`~refuel_sac_node.guidance_tracker`), the parameters (:mod:`~refuel_sac_node.config`),
the problem geometry and target filter, and the node (:mod:`~refuel_sac_node.node`). Training
is ``refuel_sac_training``; nothing here imports torch, Stable-Baselines3 or Gymnasium.
"""
