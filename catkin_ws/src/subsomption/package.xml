<?xml version="1.0"?>
<package format="2">
  <name>subsomption</name>
  <version>0.1.0</version>
  <description>The original practical's Channel message under its old package name, so that its scripts (from subsomption.msg import Channel) talk to navigation_strategies' nodes unchanged. Definition shared with navigation_strategies/Channel.</description>
  <maintainer email="dev@navstrat.invalid">navstrat developers</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
</package>
