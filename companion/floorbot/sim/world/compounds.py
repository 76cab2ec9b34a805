"""Compound furniture (tables, chairs) expanded into boxes and cylinders.

A table is a top (a thin box whose underside is at ``height_m - top_thickness_m``) on four
cylindrical legs; a chair is a seat on four thin legs with an optional backrest. Part
names are ``<name>.top``, ``<name>.leg[0..3]``, ``<name>.seat``, ``<name>.back``; every part's
``group`` is the compound's name. Sizes [m], angles [deg] CCW, world frame.
"""

from __future__ import annotations

import math

from floorbot.fileformat import Fields
from floorbot.sim.world.model import Box, Colour, Cylinder, Furniture, Point

WOOD: Colour = (139, 99, 62)


def _local_to_world(centre: Point, yaw_deg: float, u: float, v: float) -> Point:
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    return (centre[0] + c * u - s * v, centre[1] + s * u + c * v)


def _legs(
    name: str,
    centre: Point,
    size: Point,
    yaw_deg: float,
    inset_m: float,
    radius_m: float,
    height_m: float,
    colour: Colour,
) -> list[Furniture]:
    hx, hy = 0.5 * size[0] - inset_m, 0.5 * size[1] - inset_m
    corners = ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))
    return [
        Cylinder(
            name=f"{name}.leg[{index}]",
            centre=_local_to_world(centre, yaw_deg, u, v),
            radius_m=radius_m,
            z_min_m=0.0,
            height_m=height_m,
            colour=colour,
            group=name,
        )
        for index, (u, v) in enumerate(corners)
    ]


def _leg_layout(
    fields: Fields, size: Point, default_radius: float, default_inset: float
) -> tuple[float, float]:
    radius = fields.float_("leg_radius_m", default_radius, lo=0.0, lo_open=True)
    inset_limit = 0.5 * min(size) - radius
    inset = fields.float_("leg_inset_m", default_inset, lo=radius, hi=max(radius, inset_limit))
    return radius, inset


def expand_table(fields: Fields, name: str) -> list[Furniture]:
    """A table item: keys centre, size, yaw_deg, height_m (top surface, default 0.73),
    top_thickness_m (0.03), leg_radius_m (0.02), leg_inset_m (0.05), colour."""
    centre = fields.vector("centre", 2)
    size = fields.positive_vector("size", 2)
    yaw_deg = fields.float_("yaw_deg", 0.0)
    height = fields.float_("height_m", 0.73, lo=0.0, lo_open=True)
    thickness = fields.float_("top_thickness_m", 0.03, lo=0.0, hi=height, lo_open=True)
    if thickness >= height:
        raise fields.error("top_thickness_m", f"a number below height_m ({height:g})", thickness)
    radius, inset = _leg_layout(fields, (size[0], size[1]), 0.02, 0.05)
    colour = fields.colour("colour", WOOD)
    top = Box(
        name=f"{name}.top",
        centre=(centre[0], centre[1]),
        size=(size[0], size[1]),
        yaw_deg=yaw_deg,
        z_min_m=height - thickness,
        height_m=thickness,
        colour=colour,
        group=name,
    )
    legs = _legs(name, top.centre, top.size, yaw_deg, inset, radius, height - thickness, colour)
    return [top, *legs]


def expand_chair(fields: Fields, name: str) -> list[Furniture]:
    """A chair item: keys centre, yaw_deg (the way a seated person faces), size
    (default [0.42, 0.42]), seat_height_m (top of the seat, 0.45), seat_thickness_m (0.04),
    leg_radius_m (0.015), leg_inset_m (0.03), back_height_m (above the seat, 0.45; 0 for a
    stool), colour."""
    centre = fields.vector("centre", 2)
    yaw_deg = fields.float_("yaw_deg", 0.0)
    size = fields.positive_vector("size", 2) if fields.has("size") else (0.42, 0.42)
    seat_height = fields.float_("seat_height_m", 0.45, lo=0.0, lo_open=True)
    thickness = fields.float_("seat_thickness_m", 0.04, lo=0.0, lo_open=True)
    if thickness >= seat_height:
        raise fields.error(
            "seat_thickness_m", f"a number below seat_height_m ({seat_height:g})", thickness
        )
    radius, inset = _leg_layout(fields, (size[0], size[1]), 0.015, 0.03)
    back_height = fields.float_("back_height_m", 0.45, lo=0.0)
    colour = fields.colour("colour", WOOD)
    seat_centre = (centre[0], centre[1])
    seat_size = (size[0], size[1])
    parts: list[Furniture] = [
        Box(
            name=f"{name}.seat",
            centre=seat_centre,
            size=seat_size,
            yaw_deg=yaw_deg,
            z_min_m=seat_height - thickness,
            height_m=thickness,
            colour=colour,
            group=name,
        )
    ]
    leg_height = seat_height - thickness
    parts += _legs(name, seat_centre, seat_size, yaw_deg, inset, radius, leg_height, colour)
    if back_height > 0.0:
        back_depth = min(0.03, size[0])
        parts.append(
            Box(
                name=f"{name}.back",
                centre=_local_to_world(seat_centre, yaw_deg, -0.5 * (size[0] - back_depth), 0.0),
                size=(back_depth, size[1]),
                yaw_deg=yaw_deg,
                z_min_m=seat_height,
                height_m=back_height,
                colour=colour,
                group=name,
            )
        )
    return parts
