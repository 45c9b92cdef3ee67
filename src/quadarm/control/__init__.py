"""quadarm.control."""
