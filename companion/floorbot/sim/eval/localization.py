"""How well the robot knew where it was: its believed poses against the simulator's truth.

The session's map frame is the simulator's world frame, so a believed pose and the true
pose at the same time compare directly. The true trajectory is sampled every 0.1 s; it is
interpolated to each belief's time (the short way round for the heading).

"Confident wrong" (issue 9's count that must stay zero): a pose reported as localized
that is more than 30 cm or 10° from the truth.

**Aligned errors**, the absolute trajectory error of SLAM benchmarks (Sturm et al. 2012,
the TUM RGB-D benchmark): the same errors after the one rigid motion of the plane that
fits the believed positions best onto the true ones (least squares, Umeyama 1991). A map
built while cleaning has a frame of its own, anchored at the start: when the first look
around ends a few degrees off, the whole map and every belief in it are turned by that
much, and a pose 4 m from the start is 30 cm off in the world frame while the robot is
right in its own map, which is the one it plans and drives in. The world-frame figures
count that turn as error; the aligned figures do not, and ``frame_rotation_deg`` says
how large it was. With a map file the world frame is the map's, and the world-frame
figures are the ones that matter.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from floorbot.calibration.rigid2d import apply, fit_rigid
from floorbot.control.navigation import BeliefSample
from floorbot.geometry import Pose2D, interpolate_pose, wrap_angles

WRONG_M = 0.30  # [m] a localized pose this far off is confident and wrong
WRONG_RAD = math.radians(10.0)  # [rad] likewise for the heading


@dataclass(frozen=True)
class LocalizationErrors:
    """Errors of the localized beliefs [m, deg], and how often the robot was localized."""

    rms_position_m: float
    max_position_m: float
    rms_heading_deg: float
    max_heading_deg: float
    localized_fraction: float
    confident_wrong: int
    samples: int
    aligned_rms_position_m: float = math.nan
    aligned_rms_heading_deg: float = math.nan
    frame_rotation_deg: float = math.nan

    def as_dict(self) -> dict[str, float | int | None]:
        """For report.json (rounded; NaN as None)."""

        def num(value: float, digits: int) -> float | None:
            return None if math.isnan(value) else round(value, digits)

        return {
            "rms_position_m": round(self.rms_position_m, 4),
            "max_position_m": round(self.max_position_m, 4),
            "rms_heading_deg": round(self.rms_heading_deg, 3),
            "max_heading_deg": round(self.max_heading_deg, 3),
            "localized_fraction": round(self.localized_fraction, 4),
            "confident_wrong": self.confident_wrong,
            "samples": self.samples,
            "aligned_rms_position_m": num(self.aligned_rms_position_m, 4),
            "aligned_rms_heading_deg": num(self.aligned_rms_heading_deg, 3),
            "frame_rotation_deg": num(self.frame_rotation_deg, 2),
        }


def true_pose_at(times: Sequence[float], poses: Sequence[Pose2D], t_s: float) -> Pose2D:
    """The true pose at ``t_s`` [s], interpolated between trajectory samples."""
    i = bisect.bisect_right(times, t_s)
    if i <= 0:
        return poses[0]
    if i >= len(times):
        return poses[-1]
    span = times[i] - times[i - 1]
    fraction = 0.0 if span <= 0 else (t_s - times[i - 1]) / span
    return interpolate_pose(poses[i - 1], poses[i], fraction)


def localization_errors(
    beliefs: Sequence[BeliefSample],
    true_times: Sequence[float],
    true_poses: Sequence[Pose2D],
    skip_before_s: float | None = None,
) -> LocalizationErrors:
    """Compare the beliefs with the truth (module docstring). Beliefs before
    ``skip_before_s`` [s] are left out (none by default)."""
    used = [b for b in beliefs if skip_before_s is None or b.t_s >= skip_before_s]
    if not used or not true_times:
        return LocalizationErrors(math.nan, math.nan, math.nan, math.nan, 0.0, 0, 0)
    believed, truth, localized = [], [], []
    for b in used:
        true = true_pose_at(true_times, true_poses, b.t_s)
        believed.append((b.pose.x_m, b.pose.y_m, b.pose.theta_rad))
        truth.append((true.x_m, true.y_m, true.theta_rad))
        localized.append(b.localized)
    bel, tru, loc = np.array(believed), np.array(truth), np.array(localized)
    pos = np.hypot(bel[:, 0] - tru[:, 0], bel[:, 1] - tru[:, 1])
    head = np.abs(wrap_angles(bel[:, 2] - tru[:, 2]))
    wrong = int(np.count_nonzero(loc & ((pos > WRONG_M) | (head > WRONG_RAD))))
    if not loc.any():
        return LocalizationErrors(math.nan, math.nan, math.nan, math.nan, 0.0, 0, len(used))
    fit = fit_rigid(bel[loc, :2], tru[loc, :2])  # (Umeyama's fit without scale)
    aligned_pos = np.hypot(*(apply(fit, bel[loc, :2]) - tru[loc, :2]).T)
    aligned_head = wrap_angles(bel[loc, 2] + fit.theta_rad - tru[loc, 2])
    return LocalizationErrors(
        float(np.sqrt(np.mean(pos[loc] ** 2))),
        float(pos[loc].max()),
        math.degrees(float(np.sqrt(np.mean(head[loc] ** 2)))),
        math.degrees(float(head[loc].max())),
        float(loc.mean()),
        wrong,
        len(used),
        float(np.sqrt(np.mean(aligned_pos**2))),
        math.degrees(float(np.sqrt(np.mean(aligned_head**2)))),
        math.degrees(fit.theta_rad),
    )
