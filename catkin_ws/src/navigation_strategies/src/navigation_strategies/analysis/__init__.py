"""Analysis: statistics and plots of finished runs."""
