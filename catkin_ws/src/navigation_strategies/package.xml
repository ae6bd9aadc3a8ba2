<?xml version="1.0"?>
<package format="2">
  <name>navigation_strategies</name>
  <version>0.1.0</version>
  <description>Wall following and radar guidance strategies, gated by random, randomPersist or Q-learning policies; bag analysis and headless experiments.</description>
  <maintainer email="dev@navstrat.invalid">navstrat developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>rospy</depend>
  <depend>std_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>navstrat_sim</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
