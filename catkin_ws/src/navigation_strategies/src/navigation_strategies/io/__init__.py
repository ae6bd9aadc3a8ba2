"""Files: the tutorial's results CSVs, bag reading, run assembly from a recording, bag writing (no rospy)."""
