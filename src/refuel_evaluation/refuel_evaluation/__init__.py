"""refuel_evaluation: docking metrics, the campaign runner, summaries and plots."""
