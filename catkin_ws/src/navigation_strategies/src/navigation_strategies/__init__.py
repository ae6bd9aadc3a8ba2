"""navigation_strategies: strategies, gating, statistics and analysis cores (no rospy at module level)."""
