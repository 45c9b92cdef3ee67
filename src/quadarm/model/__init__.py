"""quadarm.model."""
