"""Studies of the adaptive MPC (``refuel_ampc_node``): evaluation campaigns, diagnosis, tuning,
sensitivity and the offline identification of its drogue predictors. Run each tool from the
repository root as ``python -m experiments.ampc.<tool>``; ``experiments/ampc/README.md`` lists
them and holds the lab log."""
