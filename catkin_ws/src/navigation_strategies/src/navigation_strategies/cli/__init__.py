"""Command-line programs: experiment, sweep, analyze_bag, compare_runs."""
