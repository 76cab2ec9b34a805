"""The simulated world: its model (walls, doors, furniture, floor), world files, the
world raster and ray casting in it."""
