<?xml version="1.0"?>
<package format="2">
  <name>navstrat_sim</name>
  <version>0.1.0</version>
  <description>pybullet-backed 2D simulator with the fastsim node interface (laser, radar, bumpers, odom, teleport).</description>
  <maintainer email="dev@navstrat.invalid">navstrat developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>tf2_msgs</depend>
  <depend>rosgraph_msgs</depend>
</package>
