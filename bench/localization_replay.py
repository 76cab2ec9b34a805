"""The localizer on recorded camera scans: one table, the localizer beside dead reckoning
alone and beside itself with one check taken out or put in (``--variant``: without the
view-change check on the wheels' turns, ``TrackingParams.still_turn_levels``, by default;
without the key frame check, ``key_view_gate_rad``; with the walls' axis relock,
``relock``, off by default; with the view-change check on the wheels' distances,
``still_advance_levels``, off by default), on the same scans.

A simulated clean is driven by the simulator's true pose (the ``oracle`` test double:
the path does not depend on what is being measured), and every camera scan is kept with
dead reckoning's pose at its time and the true pose. The scans are then replayed through a
fresh :class:`~floorbot.localization.localizer.Localizer` building its own map, as the
first clean in an unknown home does (``floorbot clean --sim``'s default), so a change to
the tracker is measured on exactly the same input, and quickly. Errors against the truth:
RMS and max position [cm] and heading [deg], "confident wrong" (localized, > 30 cm or
> 10° off), and the localizer's ms per scan.

    .venv/bin/python bench/localization_replay.py [--world apartment] [--seeds 0 1]
        [--seconds 300] [--cache DIR] [--driven-by oracle|localizer]
        [--variant "no turn check"|"no key frames"|"with relock"|"with advance check"]

Recording takes a few minutes per seed (camera perception), the replay some 30 s.
``--cache DIR`` keeps each recording (a pickle named after world, seed and length, and
the commit it was recorded at) and replays it on later runs: a change to the tracker is
then measured in seconds, on exactly the same scans. Delete the folder when the
perception or the strategy changes.
"""

from __future__ import annotations

import argparse
import math
import pickle
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from floorbot.control import navigation as navigation_module
from floorbot.control.navigation import Navigation
from floorbot.geometry import Pose2D, compose, wrap_angle
from floorbot.localization.localizer import LocalizerParams
from floorbot.localization.tracking import TrackingParams
from floorbot.perception import VirtualScan
from floorbot.robot_profile import RobotProfile
from floorbot.sim.eval.localization import true_pose_at
from floorbot.sim.run import LocalizationName, SimRunConfig, simulate
from floorbot.sim.world.model import World

REPO = Path(__file__).resolve().parents[1]
# the localizer beside itself with one check taken out or put in (``--variant``)
VARIANTS = {
    "no turn check": TrackingParams(still_turn_levels=0.0),  # the view-change check on turns
    "no key frames": TrackingParams(key_view_gate_rad=math.inf),  # the key frame check
    "with relock": TrackingParams(relock=True),  # the walls' axis relock (off by default)
    "with advance check": TrackingParams(still_advance_levels=2.0),  # the same on distances
}
Record = list[tuple[float, VirtualScan, Pose2D, Pose2D]]  # t, scan, odometry, truth


def record(
    world: World,
    profile: RobotProfile,
    seed: int,
    seconds: float,
    driven_by: LocalizationName = "oracle",
) -> Record:
    """Camera scans of a clean driven by the true pose (``driven_by`` "oracle"; or by the
    localizer, "localizer": the clean as the robot lives it), with odometry and truth."""
    kept: list[tuple[float, VirtualScan, Pose2D]] = []
    original = navigation_module.Navigation.on_scan

    def on_scan(  # type: ignore[no-untyped-def]
        self: Navigation, scan: VirtualScan, t_s: float, odometry: Pose2D | None = None
    ):
        kept.append((t_s, scan, odometry or self.dead_reckoning.pose_at(t_s)))
        return original(self, scan, t_s, odometry)

    navigation_module.Navigation.on_scan = on_scan  # type: ignore[method-assign]
    try:
        config = SimRunConfig(
            world, profile=profile, seed=seed, duration_s=seconds, localization=driven_by
        )
        run = simulate(config)
    finally:
        navigation_module.Navigation.on_scan = original  # type: ignore[method-assign]
    times = [s.t_s for s in run.sim.trajectory]
    poses = [s.pose for s in run.sim.trajectory]
    return [(t, scan, odo, true_pose_at(times, poses, t)) for t, scan, odo in kept]


def recorded(
    world: World,
    profile: RobotProfile,
    seed: int,
    seconds: float,
    cache: Path | None,
    driven_by: LocalizationName = "oracle",
) -> Record:
    """:func:`record`, kept in ``cache`` (or taken from it) when given."""
    if cache is None:
        return record(world, profile, seed, seconds, driven_by)
    by = "" if driven_by == "oracle" else f"-{driven_by}"
    path = cache / f"{world.name}-seed{seed}-{seconds:.0f}s{by}.pickle"
    if path.is_file():
        try:
            with path.open("rb") as f:
                commit, data = pickle.load(f)
        except (OSError, pickle.UnpicklingError, EOFError, ValueError, TypeError) as exc:
            why = f"{path} is not a recording this bench wrote ({exc}); delete it to record again"
            raise SystemExit(f"{Path(sys.argv[0]).name}: --cache: {why}") from None
        print(f"(seed {seed}: the scans recorded at {commit}, {path})", flush=True)
        return data  # type: ignore[no-any-return]
    data = record(world, profile, seed, seconds, driven_by)
    # "-dirty": recorded with changes not committed (the commit alone would not say them)
    commit = subprocess.run(["git", "-C", str(REPO), "describe", "--always", "--dirty"],
                            capture_output=True, text=True).stdout.strip() or "?"  # fmt: skip
    cache.mkdir(parents=True, exist_ok=True)
    partial = path.with_suffix(".partial")
    with partial.open("wb") as f:
        pickle.dump((commit, data), f)
    partial.replace(path)
    return data


def recording_arguments(
    parser: argparse.ArgumentParser, seconds_s: float, driven_by: LocalizationName
) -> None:
    """The arguments every bench on these recordings takes (see :func:`recording_setup`)."""
    parser.add_argument("--world", default="apartment")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--seconds", type=float, default=seconds_s, help="[s] recorded per seed")
    parser.add_argument("--cache", type=Path, metavar="DIR",
                        help="keep the recordings here and replay them on later runs")  # fmt: skip
    parser.add_argument("--driven-by", choices=["oracle", "localizer"], default=driven_by,
                        help="what drives the recorded clean: true pose or localizer")  # fmt: skip


def recording_setup(args: argparse.Namespace, bench: str) -> tuple[RobotProfile, World]:
    """The robot profile and the world :func:`recording_arguments` name; a bad ``--seconds``,
    ``--cache`` or ``--world`` is one line naming ``bench`` and exit 1."""
    if not args.seconds > 0:
        raise SystemExit(f"{bench}: --seconds must be > 0, got {args.seconds:g}")
    if args.cache is not None and args.cache.exists() and not args.cache.is_dir():
        raise SystemExit(f"{bench}: --cache {args.cache}: not a folder; "
                         "expected a folder to keep the recordings in")  # fmt: skip
    profile = RobotProfile.from_file(REPO / "calibration" / "robot.yaml")
    try:
        world = World.named(args.world)
    except KeyError as exc:
        raise SystemExit(f"{bench}: --world: {exc.args[0]}") from None
    return profile, world


def errors(estimates: list[tuple[Pose2D, bool]], truth: list[Pose2D]) -> dict[str, float]:
    pairs = list(zip(estimates, truth, strict=True))
    e = np.array([math.hypot(p.x_m - q.x_m, p.y_m - q.y_m) for (p, _), q in pairs])
    h = np.array([math.degrees(wrap_angle(p.theta_rad - q.theta_rad)) for (p, _), q in pairs])
    localized = np.array([ok for _, ok in estimates])
    wrong = localized & ((e > 0.30) | (np.abs(h) > 10.0))
    return {
        "rms_cm": 100 * float(np.sqrt((e**2).mean())),
        "max_cm": 100 * float(e.max()),
        "rms_deg": float(np.sqrt((h**2).mean())),
        "max_deg": float(np.abs(h).max()),
        "wrong": int(wrong.sum()),
    }


def replay(
    data: Record, start: Pose2D, profile: RobotProfile, params: LocalizerParams | None = None
) -> tuple[dict[str, float], float]:
    """The localizer building its own map on the recorded scans; (errors, ms per scan)."""
    nav = Navigation(profile, None, start, localizer_params=params)
    estimates: list[tuple[Pose2D, bool]] = []
    t0 = time.perf_counter()
    for t, scan, odometry, _ in data:
        est = nav.on_scan(scan, t, odometry)  # localizes and maps, as in the session
        estimates.append((est.pose, est.localized))
    ms = 1e3 * (time.perf_counter() - t0) / max(len(data), 1)
    return errors(estimates, [d[3] for d in data]), ms


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    recording_arguments(parser, 300.0, "oracle")
    parser.add_argument("--variant", choices=sorted(VARIANTS), default="no turn check",
                        help="the localizer is also replayed so (default: without the "
                        "still-turn check)")  # fmt: skip
    args = parser.parse_args()
    profile, world = recording_setup(args, "localization_replay.py")
    print(f"{args.world}, {args.seconds:.0f} s recorded per seed, camera scans, own map")
    header = f"{'seed':>4} {'method':<16} {'RMS cm':>7} {'max cm':>7} {'RMS °':>6} {'max °':>6}"
    print(header + f" {'wrong':>6} {'ms/scan':>8} {'scans':>6}")
    for seed in args.seeds:
        data = recorded(world, profile, seed, args.seconds, args.cache, args.driven_by)
        dead = errors([(compose(world.start, d[2]), True) for d in data], [d[3] for d in data])
        located, ms = replay(data, world.start, profile)
        variant = LocalizerParams(tracking=VARIANTS[args.variant])
        without, ms_without = replay(data, world.start, profile, variant)
        for name, row, cost in (
            ("dead reckoning", dead, math.nan),
            (args.variant, without, ms_without),
            ("localizer", located, ms),
        ):
            print(
                f"{seed:>4} {name:<16} {row['rms_cm']:7.1f} {row['max_cm']:7.1f} "
                f"{row['rms_deg']:6.2f} {row['max_deg']:6.1f} {int(row['wrong']):6d} "
                f"{cost:8.1f} {len(data):6d}",
                flush=True,
            )


if __name__ == "__main__":
    main()
