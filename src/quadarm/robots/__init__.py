"""quadarm.robots."""
