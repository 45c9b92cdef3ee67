"""quadarm.estimation."""
