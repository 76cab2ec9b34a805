"""Physics of the simulated robot: skid-steer kinematics and collisions."""
