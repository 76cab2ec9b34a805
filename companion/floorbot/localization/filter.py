"""The pose filter: an extended Kalman filter of dead reckoning and localization fixes,
which also learns how dead reckoning errs.

Seed 000 names the Kalman filter as its next step for fusing odometry with what the
sensors see; here it keeps the pose continuous between seed 002's localization fixes.

State: the robot's pose (x [m], y [m], θ [rad]) in the map frame, and three odometry
corrections that are not known in advance and differ from one robot to the next (no two
gear motors are alike; the motion constants are measured once, and floors differ):

* ``scale`` [-]: the robot drives (1 + scale) times the distance dead reckoning says;
* ``curvature`` [rad/m]: it turns this much per metre driven that dead reckoning does
  not see (the two sides' motors differ);
* ``spin`` [-]: it turns (1 + spin) times the angle dead reckoning says.

Each scan-to-map fix corrects the pose, and through the correlations the prediction
builds up, the corrections too: the filter calibrates dead reckoning as the robot drives
(an augmented-state EKF; Thrun, Burgard & Fox, *Probabilistic Robotics* §7.4 for the EKF,
the augmentation as in odometry self-calibration, e.g. Martinelli et al. 2007).

* **Predict** with the dead-reckoned motion δ = (dx, dy, dθ) since the last step, in the
  robot frame at the step's start: the corrected motion is ((1 + scale) dx,
  (1 + scale) dy, (1 + spin) dθ + curvature · |d|); the pose moves by it; the covariance
  grows by the Jacobians and the motion noise (``MotionNoise``: what the corrections do
  not explain, e.g. wheel slip).
* **Update** with a pose fix z and its covariance R (3×3, over the pose).

Angles: θ is not wrapped (it accumulates turns); innovations in θ are.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorbot.geometry import Pose2D, compose


@dataclass(frozen=True)
class MotionNoise:
    """How uncertain dead reckoning is beyond what the learnt corrections explain.

    Attributes:
        distance_fraction: std of the distance driven, as a fraction of it.
        turn_fraction: std of a turn, as a fraction of it.
        drift_rad_per_m: [rad/m] std of the heading change per metre driven.
        scale_std, curvature_std_rad_per_m, spin_std: prior stds of the three learnt
            corrections (module docstring).
        correction_walk_per_m: how much the corrections may change per metre driven
            (std, in their own units): floors and batteries change.
        floor_m, floor_rad: [m], [rad] minimum stds of each step (numerical floor).
    """

    distance_fraction: float = 0.02
    turn_fraction: float = 0.06
    drift_rad_per_m: float = 0.02
    scale_std: float = 0.05
    curvature_std_rad_per_m: float = 0.06
    spin_std: float = 0.05
    correction_walk_per_m: float = 0.002
    floor_m: float = 1e-4
    floor_rad: float = 1e-4

    @classmethod
    def for_motion(cls, measured: bool) -> MotionNoise:
        """Measured motion constants (``floorbot calibrate motion``) are good to a few
        per cent; constants derived from the wheel speed and the track width ignore the
        skid-steer scrub (the robot turns up to 40 % slower than they say) and the dead
        band: their corrections start far more uncertain."""
        if measured:
            return cls()
        return cls(scale_std=0.2, curvature_std_rad_per_m=0.1, spin_std=0.5)


STATE = 6  # x, y, theta, scale, curvature, spin


@dataclass(frozen=True)
class FilterState:
    """The filter's estimate, to save and restore it (a resumed session).

    Attributes:
        mean: (6,) pose (x [m], y [m], θ [rad], map frame) and the corrections (scale [-],
            curvature [rad/m], spin [-]).
        covariance: (6, 6) over the same.
    """

    mean: NDArray[np.float64]
    covariance: NDArray[np.float64]


class PoseFilter:
    """The EKF of the module docstring.

    Args:
        pose: initial pose (map frame).
        covariance: (3, 3) initial covariance of the pose.
        noise: motion noise and the corrections' priors.
    """

    def __init__(
        self, pose: Pose2D, covariance: NDArray[np.float64], noise: MotionNoise | None = None
    ) -> None:
        self.noise = n = noise or MotionNoise()
        self.state = np.array([*pose, 0.0, 0.0, 0.0], dtype=np.float64)
        self.full_covariance = np.zeros((STATE, STATE))
        self.full_covariance[:3, :3] = np.asarray(covariance, dtype=np.float64).reshape(3, 3)
        self.full_covariance[3:, 3:] = np.diag(
            [n.scale_std**2, n.curvature_std_rad_per_m**2, n.spin_std**2]
        )

    @property
    def pose(self) -> Pose2D:
        """The current estimate."""
        return Pose2D(float(self.state[0]), float(self.state[1]), float(self.state[2]))

    @property
    def covariance(self) -> NDArray[np.float64]:
        """(3, 3) covariance of the pose."""
        return self.full_covariance[:3, :3]

    @property
    def corrections(self) -> tuple[float, float, float]:
        """The learnt (scale [-], curvature [rad/m], spin [-])."""
        return float(self.state[3]), float(self.state[4]), float(self.state[5])

    @property
    def position_std_m(self) -> float:
        """[m] the std of the position along its worst direction."""
        return math.sqrt(max(float(np.linalg.eigvalsh(self.covariance[:2, :2]).max()), 0.0))

    @property
    def heading_std_rad(self) -> float:
        """[rad] the std of the heading."""
        return math.sqrt(max(float(self.covariance[2, 2]), 0.0))

    def corrected(self, delta: Pose2D) -> Pose2D:
        """The motion dead reckoning reported as ``delta``, corrected (module docstring)."""
        scale, curvature, spin = self.corrections
        dist = math.hypot(delta.x_m, delta.y_m)
        return Pose2D(
            (1.0 + scale) * delta.x_m,
            (1.0 + scale) * delta.y_m,
            (1.0 + spin) * delta.theta_rad + curvature * dist,
        )

    def predict(self, delta: Pose2D) -> None:
        """Move by the dead-reckoned ``delta`` (robot frame at the step's start)."""
        n = self.noise
        dist = math.hypot(delta.x_m, delta.y_m)
        move = self.corrected(delta)
        theta = float(self.state[2])
        c, s = math.cos(theta), math.sin(theta)
        # d(pose') / d(pose)
        f = np.eye(STATE)
        f[0, 2] = -s * move.x_m - c * move.y_m
        f[1, 2] = c * move.x_m - s * move.y_m
        # d(pose') / d(corrections): the translation scales with 1 + scale, the heading
        # with the curvature and the spin
        f[0, 3] = c * delta.x_m - s * delta.y_m
        f[1, 3] = s * delta.x_m + c * delta.y_m
        f[2, 4] = dist
        f[2, 5] = delta.theta_rad
        # motion noise, in the robot frame of the step's start, rotated into the map
        sd_forward = max(n.distance_fraction * dist, n.floor_m)
        sd_side = max(0.2 * n.distance_fraction * dist, n.floor_m)
        sd_turn = max(
            n.turn_fraction * abs(delta.theta_rad) + n.drift_rad_per_m * dist, n.floor_rad
        )
        g = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        q = np.zeros((STATE, STATE))
        q[:3, :3] = g @ np.diag([sd_forward**2, sd_side**2, sd_turn**2]) @ g.T
        walk = (n.correction_walk_per_m**2) * (dist + 0.1 * abs(delta.theta_rad))
        q[3:, 3:] = np.diag([walk, walk, walk])
        pose = compose(self.pose, move)
        self.state[:3] = pose
        self.full_covariance = f @ self.full_covariance @ f.T + q

    def update(self, z: Pose2D, r: NDArray[np.float64]) -> float:
        """Fuse a pose fix ``z`` with covariance ``r`` (3, 3); returns the Mahalanobis
        distance of the innovation (how well the fix agrees with the prediction)."""
        innovation = np.array(z, dtype=np.float64) - self.state[:3]
        innovation[2] = math.remainder(float(innovation[2]), math.tau)
        p = self.full_covariance
        s = p[:3, :3] + r
        s_inv = np.linalg.inv(s)
        gain = p[:, :3] @ s_inv  # H = [I3 0]
        self.state = self.state + gain @ innovation
        joseph = np.eye(STATE)
        joseph[:, :3] -= gain
        # Joseph form keeps the covariance symmetric and positive
        self.full_covariance = joseph @ p @ joseph.T + gain @ r @ gain.T
        self._bound_corrections()
        return float(math.sqrt(max(float(innovation @ s_inv @ innovation), 0.0)))

    def update_heading(self, theta_rad: float, variance_rad2: float) -> float:
        """Fuse a measurement of the heading alone [rad] with its variance [rad²];
        returns the innovation in stds."""
        innovation = math.remainder(theta_rad - float(self.state[2]), math.tau)
        p = self.full_covariance
        s = float(p[2, 2]) + variance_rad2
        gain = p[:, 2] / s
        self.state = self.state + gain * innovation
        joseph = np.eye(STATE)
        joseph[:, 2] -= gain
        self.full_covariance = joseph @ p @ joseph.T + variance_rad2 * np.outer(gain, gain)
        self._bound_corrections()
        return abs(innovation) / math.sqrt(s)

    def mahalanobis(self, z: Pose2D, r: NDArray[np.float64]) -> float:
        """How far a fix lies from the prediction, in stds of both (no update)."""
        innovation = np.array(z, dtype=np.float64) - self.state[:3]
        innovation[2] = math.remainder(float(innovation[2]), math.tau)
        s = self.covariance + r
        return float(math.sqrt(max(float(innovation @ np.linalg.solve(s, innovation)), 0.0)))

    def set(self, pose: Pose2D, covariance: NDArray[np.float64]) -> None:
        """Replace the pose estimate (a relocalization); the learnt corrections stay,
        their correlations with the old pose are dropped."""
        theta = float(self.state[2])
        # keep the heading continuous with the old one (it is not wrapped)
        self.state[:3] = [
            pose.x_m,
            pose.y_m,
            theta + math.remainder(pose.theta_rad - theta, math.tau),
        ]
        self.full_covariance[:3, :] = 0.0
        self.full_covariance[:, :3] = 0.0
        self.full_covariance[:3, :3] = 0.5 * (covariance + covariance.T)

    def set_heading(self, theta_rad: float, variance_rad2: float) -> None:
        """Replace the heading alone (a turn found not to have happened): the position and
        the learnt corrections stay, the heading's correlations are dropped (a measurement
        update would have taught the spin scale that the wheels turn slower than they
        do)."""
        theta = float(self.state[2])
        self.state[2] = theta + math.remainder(theta_rad - theta, math.tau)
        self.full_covariance[2, :] = 0.0
        self.full_covariance[:, 2] = 0.0
        self.full_covariance[2, 2] = variance_rad2

    def to_state(self) -> FilterState:
        """A copy of the estimate."""
        return FilterState(self.state.copy(), self.full_covariance.copy())

    def restore(self, saved: FilterState) -> None:
        """Hold ``saved`` again; the motion noise stays this filter's.

        Raises:
            ValueError: not a 6-D mean with its 6×6 covariance.
        """
        mean = np.asarray(saved.mean, dtype=np.float64).reshape(-1)
        cov = np.asarray(saved.covariance, dtype=np.float64)
        if mean.shape != (STATE,) or cov.shape != (STATE, STATE):
            raise ValueError(
                f"filter state: expected a ({STATE},) mean and a ({STATE}, {STATE}) "
                f"covariance, found {mean.shape} and {cov.shape}"
            )
        self.state = mean.copy()
        self.full_covariance = cov.copy()

    def inflate(self, variances: tuple[float, float, float]) -> None:
        """Add to the pose's variances (x [m²], y [m²], θ [rad²])."""
        self.full_covariance[:3, :3] += np.diag(variances)

    def _bound_corrections(self) -> None:
        # a correction beyond these is a fault, not a calibration: keep the model sane
        self.state[3] = float(np.clip(self.state[3], -0.5, 0.5))
        self.state[4] = float(np.clip(self.state[4], -0.5, 0.5))
        self.state[5] = float(np.clip(self.state[5], -0.6, 0.6))
