"""ROS conventions that rosbags leaves to its users: a tf buffer and stamp pairing."""
