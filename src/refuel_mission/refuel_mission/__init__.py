"""refuel_mission: the mode switch, the mission plan, the controller registry and the
in-process runner."""
