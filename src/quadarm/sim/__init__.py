"""quadarm.sim."""
