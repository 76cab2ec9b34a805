"""The simulated robot: world, physics, the camera renderer, the board (firmware in the
loop, serial cable, simavr), ground-truth evaluation, and the wiring of a simulated run.

Imports run one way: ``world`` <- ``physics``, ``eval``; ``board`` stands alone;
``simulator`` uses them all; ``render`` and ``oracle`` read the simulator; ``run`` wires a
session.
"""
