"""navstrat_sim: the pybullet-backed simulator core (no rospy at module level).

Its contract (robot and sensor facts, topic and frame names) is :mod:`navstrat_sim.contract`.
"""

from navstrat_sim.contract import STEP_DT

__all__ = ['STEP_DT']
