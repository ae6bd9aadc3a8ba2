"""navstrat_sim: the pybullet-backed simulator core (no rospy at module level)."""

STEP_DT = 1.0 / 30.0  # s of simulated time per step (fastsim's 30 Hz)
