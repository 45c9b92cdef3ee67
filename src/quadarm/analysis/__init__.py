"""quadarm.analysis."""
