"""Cores: strategies, gating, trials, sensing and the contract (pure Python + numpy; no rospy, messages or matplotlib)."""
