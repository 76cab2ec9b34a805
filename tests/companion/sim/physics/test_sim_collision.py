"""Collision: zero penetration, no tunnelling through thin legs, contact events."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray
from sim_worlds import room

from floorbot.geometry import Pose2D
from floorbot.robot_profile import Footprint, RobotProfile
from floorbot.sim.physics.collision import (
    BISECTION_TOLERANCE_M,
    CollisionChecker,
    ContactState,
    MotionResult,
    footprint_samples,
)
from floorbot.sim.physics.kinematics import DriveState, SimRobotHardware, step_drive
from floorbot.sim.world.model import DEFAULT_WORLD, Cylinder, World
from floorbot.sim.world.raster import rasterize_world

PROFILE = RobotProfile()
HALF_LENGTH = 0.13
HALF_WIDTH = 0.09
DRIVE = SimRobotHardware(motor_time_constant_s=0.0)  # 0.30 m/s at full PWM


def checker_for(width_m: float, depth_m: float) -> CollisionChecker:
    raster = rasterize_world(room(width_m, depth_m), resolution_m=0.01)
    return CollisionChecker.for_robot(raster, PROFILE)


def drive(
    checker: CollisionChecker, start: Pose2D, outputs: tuple[int, int, int, int], seconds: float
) -> tuple[DriveState, ContactState, list[Pose2D]]:
    state, contact, poses = DriveState(start), ContactState(), [start]
    for _ in range(round(seconds / 0.01)):
        target = step_drive(DRIVE, state, outputs, 0.01)
        result, contact = checker.move(state.pose, target.pose, contact)
        state = DriveState(result.pose, target.wheel_speed_m_s)
        poses.append(result.pose)
    return state, contact, poses


def test_footprint_samples_cover_the_rectangle() -> None:
    points = footprint_samples(Footprint(0.26, 0.18, 0.02), 0.01)
    assert points[:, 0].min() == pytest.approx(0.02 - 0.13)
    assert points[:, 0].max() == pytest.approx(0.02 + 0.13)
    assert (points[:, 1].min(), points[:, 1].max()) == (pytest.approx(-0.09), pytest.approx(0.09))
    front = np.sort(points[np.isclose(points[:, 0], 0.15), 1])
    assert np.diff(front).max() <= 0.005 + 1e-12  # perimeter every half cell
    grown = footprint_samples(Footprint(0.26, 0.18, 0.0), 0.01, margin_m=0.02)
    assert grown[:, 0].max() == pytest.approx(0.15)


def test_free_and_colliding_poses() -> None:
    checker = checker_for(width_m=2.0, depth_m=2.0)
    assert not checker.collides(Pose2D(1.0, 1.0, 0.3))
    assert not checker.collides(Pose2D(2.0 - HALF_LENGTH - 0.001, 1.0, 0.0))
    assert checker.collides(Pose2D(2.0 - HALF_LENGTH + 0.001, 1.0, 0.0))
    # turned 90 deg, the narrow side faces the wall
    assert not checker.collides(Pose2D(2.0 - HALF_WIDTH - 0.001, 1.0, math.pi / 2))
    assert checker.collides(Pose2D(2.0 - HALF_WIDTH + 0.001, 1.0, math.pi / 2))
    assert checker.collides(Pose2D(50.0, 1.0, 0.0))  # off the map


def test_driving_into_a_wall_stops_short_with_zero_penetration() -> None:
    checker = checker_for(width_m=2.0, depth_m=2.0)
    state, contact, poses = drive(checker, Pose2D(1.0, 1.0, 0.0), (255, 255, 255, 255), 4.0)
    front = state.pose.x_m + HALF_LENGTH
    assert 2.0 - BISECTION_TOLERANCE_M - 1e-9 <= front < 2.0
    assert not any(checker.collides(p) for p in poses)
    assert max(p.x_m for p in poses) + HALF_LENGTH < 2.0
    assert contact.events == 1  # pushing on for seconds is one contact
    assert contact.in_contact


def test_turning_into_a_wall_stops_the_turn() -> None:
    checker = checker_for(width_m=2.0, depth_m=2.0)
    # 0.1 m from the wall: a corner would swing to 0.158 m from the centre
    start = Pose2D(2.0 - HALF_LENGTH - 0.01, 1.0, 0.0)
    state, contact, poses = drive(checker, start, (255, 255, -255, -255), 1.0)
    assert contact.events == 1
    assert 0.0 < state.pose.theta_rad < 0.5
    assert not any(checker.collides(p) for p in poses)


def test_thin_chair_leg_is_not_tunnelled_through() -> None:
    leg = Cylinder("leg", (2.0, 1.0), 0.015, height_m=0.45)
    raster = rasterize_world(room(3.0, 2.0, furniture=(leg,)), resolution_m=0.01)
    checker = CollisionChecker.for_robot(raster, PROFILE)
    state, contact, poses = drive(checker, Pose2D(1.0, 1.0, 0.0), (255, 255, 255, 255), 5.0)
    front = state.pose.x_m + HALF_LENGTH
    assert 2.0 - 0.015 - 0.01 - BISECTION_TOLERANCE_M <= front < 2.0 - 0.015 + 1e-9
    assert not any(checker.collides(p) for p in poses)
    assert contact.events == 1
    # one huge step straight through the leg is stopped too
    result = checker.resolve_motion(Pose2D(1.0, 1.0, 0.0), Pose2D(3.0, 1.0, 0.0))
    assert result.collided
    assert result.pose.x_m + HALF_LENGTH < 2.0 - 0.015 + 1e-9


def test_a_leg_passes_beside_the_footprint() -> None:
    leg = Cylinder("leg", (2.0, 1.0 + HALF_WIDTH + 0.03), 0.015, height_m=0.45)
    raster = rasterize_world(room(3.0, 2.0, furniture=(leg,)), resolution_m=0.01)
    checker = CollisionChecker.for_robot(raster, PROFILE)
    result = checker.resolve_motion(Pose2D(1.0, 1.0, 0.0), Pose2D(2.5, 1.0, 0.0))
    assert result == MotionResult(Pose2D(2.5, 1.0, 0.0), False)


def test_contact_events_count_new_contacts_only() -> None:
    checker = checker_for(width_m=2.0, depth_m=2.0)
    state, contact, _ = drive(checker, Pose2D(1.0, 1.0, 0.0), (255, 255, 255, 255), 4.0)
    # back off 3 cm, which clears the 1 cm release margin, then push again
    for _ in range(10):
        target = step_drive(DRIVE, state, (-255, -255, -255, -255), 0.01)
        result, contact = checker.move(state.pose, target.pose, contact)
        state = DriveState(result.pose)
    assert not contact.in_contact and contact.events == 1
    for _ in range(30):
        target = step_drive(DRIVE, state, (255, 255, 255, 255), 0.01)
        result, contact = checker.move(state.pose, target.pose, contact)
        state = DriveState(result.pose)
    assert contact.events == 2


def test_contact_state_rules() -> None:
    state = ContactState()
    state = state.after(collided=True, separated=False)
    assert state == ContactState(1, True, True)
    state = state.after(collided=True, separated=False)
    assert state == ContactState(1, True, False)
    state = state.after(collided=False, separated=False)  # free but still close
    assert state == ContactState(1, True, False)
    state = state.after(collided=True, separated=False)
    assert state.events == 1
    state = state.after(collided=False, separated=True)
    assert state == ContactState(1, False, False)
    assert state.after(collided=True, separated=False) == ContactState(2, True, True)


def test_starting_in_collision() -> None:
    checker = checker_for(width_m=2.0, depth_m=2.0)
    stuck = Pose2D(1.95, 1.0, 0.0)
    assert checker.resolve_motion(stuck, Pose2D(1.96, 1.0, 0.0)) == MotionResult(stuck, True)
    assert checker.resolve_motion(stuck, Pose2D(1.0, 1.0, 0.0)) == MotionResult(
        Pose2D(1.0, 1.0, 0.0), False
    )


def test_the_mask_is_not_changed() -> None:
    raster = rasterize_world(room(2.0, 2.0), resolution_m=0.01)
    mask = raster.blocking_mask(0.12)
    before = mask.copy()
    checker = CollisionChecker(mask, raster.origin_x_m, raster.origin_y_m, 0.01, PROFILE.footprint)
    checker.resolve_motion(Pose2D(1.0, 1.0, 0.0), Pose2D(3.0, 1.0, 0.0))
    assert np.array_equal(mask, before)


def test_the_clearance_shortcut_agrees_with_every_sample() -> None:
    """Most checks end on the clearance map (nothing that blocks within the footprint's
    reach); the verdicts are those of testing every footprint sample against the mask."""
    raster = rasterize_world(World.named(DEFAULT_WORLD), resolution_m=0.01)
    checker = CollisionChecker.for_robot(raster, PROFILE)
    blocking = raster.blocking_mask(PROFILE.height_m)
    rows, cols = blocking.shape
    body = footprint_samples(PROFILE.footprint, raster.resolution_m)
    grown = footprint_samples(PROFILE.footprint, raster.resolution_m, margin_m=0.01)

    def hits(pose: Pose2D, points: NDArray[np.float64]) -> bool:
        c, s = math.cos(pose.theta_rad), math.sin(pose.theta_rad)
        x = pose.x_m + c * points[:, 0] - s * points[:, 1]
        y = pose.y_m + s * points[:, 0] + c * points[:, 1]
        col = np.floor((x - raster.origin_x_m) / raster.resolution_m).astype(np.int64)
        row = np.floor((y - raster.origin_y_m) / raster.resolution_m).astype(np.int64)
        off = (col < 0) | (col >= cols) | (row < 0) | (row >= rows)
        return bool(off.any() or blocking[row, col].any())

    rng = np.random.default_rng(5)
    x0, y0 = raster.origin_x_m, raster.origin_y_m
    poses = [
        Pose2D(float(x), float(y), float(t))
        for x, y, t in zip(rng.uniform(x0 + 0.3, x0 + cols * 0.01 - 0.3, 3000),
                           rng.uniform(y0 + 0.3, y0 + rows * 0.01 - 0.3, 3000),
                           rng.uniform(-math.pi, math.pi, 3000), strict=True)
    ]  # fmt: skip
    verdicts = [checker.collides(p) for p in poses]
    assert 0.2 < np.mean(verdicts) < 0.8  # free space and obstacles both
    assert verdicts == [hits(p, body) for p in poses]
    assert [checker.is_separated(p) for p in poses] == [not hits(p, grown) for p in poses]
