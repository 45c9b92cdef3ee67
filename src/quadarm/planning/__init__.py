"""quadarm.planning."""
