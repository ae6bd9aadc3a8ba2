"""ROS nodes: message conversion and loops around the cores (each node imports rospy and messages lazily)."""
