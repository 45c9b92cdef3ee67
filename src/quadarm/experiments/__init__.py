"""quadarm.experiments."""
