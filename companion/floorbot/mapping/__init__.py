"""Maps: the occupancy grid the robot builds, and map files (ROS map_server YAML + PGM)."""
