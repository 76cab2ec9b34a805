"""The synthetic camera: what the robot's camera sees, rendered from the world."""
