<?xml version="1.0"?>
<package format="2">
  <name>fastsim</name>
  <version>0.1.0</version>
  <description>The original fastsim's Teleport service under its old name, so that the practical's original scripts (from fastsim.srv import *) call navstrat_sim's simulator unchanged. Definition shared with navstrat_sim/Teleport.</description>
  <maintainer email="dev@navstrat.invalid">navstrat developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
</package>
