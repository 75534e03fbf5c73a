"""SAC rendezvous studies: SAC against DDPG under the same recipe, budget and seeds."""
