"""navstrat_sim: the pybullet-backed simulator core (no rospy at module level)."""
