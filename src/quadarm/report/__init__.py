"""quadarm.report."""
