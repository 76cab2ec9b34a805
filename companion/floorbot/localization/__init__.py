"""Where the robot is: dead reckoning, the pose filter, and seed 002's self-localization
(wall segments, the angles between them, voting, refinement by segment matching)."""
