"""floorbot: companion software and simulator for a camera-guided robot vacuum.

Frames and units used everywhere in this package (see docs/architecture.md):
world/map frame x, y [m], heading theta [rad] counter-clockwise; robot frame x forward,
y left, origin at the centre of the axle; SI units only inside the package.
"""

__version__ = "0.1.0"
