"""navigation_strategies: strategies, gating, statistics and analysis cores (no rospy at module level).

``__version__`` is the version of the whole project (the ``navstrat`` distribution, its command and the catkin
packages' ``package.xml``, which a test checks against it).
"""

__version__ = '0.1.0'
