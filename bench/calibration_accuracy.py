"""Accuracy of ``floorbot calibrate``: prints the table of issue 8, asserts nothing.

Usage:
    .venv/bin/python bench/calibration_accuracy.py [--seed N] [--images DIR] [--clean-s S]

1. Simulator truth. A simulated robot whose TRUE camera differs from the shipped profile
   (focal lengths, principal point, distortion, height, tilt, roll, pan axis, a servo
   whose 170° is not +55°) and whose motors differ (gains within ±5 %, a dead band, wheel
   lag, slip noise; seed --seed) is calibrated by the wizard's own code, starting from the
   shipped profile: intrinsics from rendered board views, then floor, mount, motion and
   servo on the simulated bench. Compared with the truth:
   floor points within 1.5 m of the robot that the camera sees at the centre preset (the
   pixel the true camera puts each at, mapped back through the calibrated profile);
   T (the camera's yaw and foot point at the centre preset); height and tilt; the yaw at
   each preset; each motion constant (the curvature by the side speeds it stands for:
   ``curvature_rows``).
2. Real photographs: OpenCV's sample chessboard views left01..14.jpg (9x6 inner corners;
   Debian's opencv-doc package) solved by the wizard's ``--images`` path and by OpenCV's
   own tutorial pipeline (``findChessboardCorners``, ``cornerSubPix`` 11x11,
   ``calibrateCamera``), side by side.
3. ``floorbot calibrate all --sim`` (the simulator's default camera, as ``floorbot clean
   --sim`` sees), its K against that camera, and a simulated clean with its profile, with
   the shipped one and with a control (the shipped profile with fx and fy 0.1 px off, a
   change no calibration resolves), same world, seed and duration, side by side. The
   sessions are chaotic: the control alone moved five 600 s cleans' mean by 2.8 points. So
   "no worse" is: the wizard's mean at most the larger of 1 point and the control's
   distance below the shipped profile's.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import glob
import io
import math
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np

from floorbot.calibration.camera import CameraProfile, Intrinsics, Mount, ServoScale
from floorbot.calibration.coverage import coverage, view_parameters
from floorbot.calibration.intrinsics import Board, calibrate_intrinsics, detect_board
from floorbot.calibration.results import Results, floor_to_robot_of, updated_camera_profile
from floorbot.calibration.sim_rig import (
    board_poses,
    open_sim_bench,
    render_board,
    true_motion_constants,
)
from floorbot.calibration.wizard import ROBOT_STEPS, run_robot_steps
from floorbot.cli.main import main as floorbot
from floorbot.robot_profile import MotionConstants, RobotProfile

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / "calibration" / "camera.yaml"
OPENCV_SAMPLES = "/usr/share/doc/opencv-doc/examples/data"
TRUE_CAMERA = CameraProfile(
    name="simulated camera as built",
    intrinsics=Intrinsics(
        fx=326.0, fy=324.5, cx=323.1, cy=236.2, dist=(-0.29, 0.085, 0.0005, -0.0003, -0.01)
    ),
    mount=Mount(
        pan_axis_x_m=0.097,
        pan_axis_y_m=0.004,
        forward_offset_m=0.022,
        height_m=0.1437,
        tilt_rad=math.radians(26.2),
        roll_rad=math.radians(0.8),
    ),
    servo=ServoScale(centre_deg=113.5, sign=1, gain=0.96),
)


def floor_errors_mm(
    truth: CameraProfile, estimate: CameraProfile, pan_rad: float, within_m: float = 1.5
) -> tuple[float, float, int]:
    """(max, RMS [mm], count) of the floor error over a 2 cm grid of floor points within
    ``within_m`` of the robot's centre that the true camera sees in its picture (points
    beyond the lens's field of view, which the distortion polynomial folds back into the
    picture, are not seen: they fail the true camera's own round trip)."""
    xs, ys = np.meshgrid(np.arange(-1.5, 1.51, 0.02), np.arange(-1.5, 1.51, 0.02))
    points = np.column_stack([xs.ravel(), ys.ravel()])
    points = points[np.hypot(points[:, 0], points[:, 1]) <= within_m]
    pixels = truth.floor_to_pixels(points, pan_rad)
    i = truth.intrinsics
    inside = np.isfinite(pixels).all(axis=1)
    inside &= (pixels[:, 0] >= 0) & (pixels[:, 0] <= i.width_px - 1)
    inside &= (pixels[:, 1] >= 0) & (pixels[:, 1] <= i.height_px - 1)
    round_trip = np.full(len(points), np.inf)
    round_trip[inside] = np.linalg.norm(
        truth.pixels_to_floor(pixels[inside], pan_rad) - points[inside], axis=1
    )
    inside &= round_trip < 1e-3
    back = estimate.pixels_to_floor(pixels[inside], pan_rad)
    error = np.linalg.norm(back - points[inside], axis=1) * 1000.0
    error = np.where(np.isfinite(error), error, np.inf)
    return float(error.max()), float(np.sqrt(np.mean(error**2))), int(inside.sum())


def simulator_truth(seed: int, save: Path | None = None) -> list[tuple[str, str, str, str]]:
    """Rows (what, measured, goal, met) of part 1."""
    base = CameraProfile.from_file(SHIPPED)
    robot_profile = RobotProfile.from_file(REPO / "calibration" / "robot.yaml")
    board = Board()
    rng = np.random.default_rng(seed)
    views = []
    for pose in board_poses(TRUE_CAMERA, board, 20, rng):
        found = detect_board(render_board(TRUE_CAMERA, board, pose, rng), board)
        if not isinstance(found, str):
            views.append(found)
    results = Results(intrinsics=calibrate_intrinsics(views))
    camera = updated_camera_profile(base, robot_profile, Results(intrinsics=results.intrinsics))
    bench_sim = open_sim_bench(TRUE_CAMERA, robot_profile, seed)
    start = time.perf_counter()
    try:
        bench = bench_sim.bench(camera, robot_profile)
        run_robot_steps(bench, ROBOT_STEPS, results)
    finally:
        bench_sim.close()
    wall = time.perf_counter() - start
    estimate = updated_camera_profile(base, robot_profile, results)
    if save is not None:
        estimate.to_file(save)
    rows: list[tuple[str, str, str, str]] = []

    def row(what: str, value: float, goal: float, unit: str, fmt: str = ".2f") -> None:
        rows.append(
            (what, f"{value:{fmt}} {unit}", f"< {goal:g} {unit}", "yes" if value < goal else "NO")
        )

    centre = robot_profile.servo.centre_deg
    worst, rms, n = floor_errors_mm(TRUE_CAMERA, estimate, TRUE_CAMERA.servo.pan_rad(centre))
    row(
        f"floor points ≤ 1.5 m, centre preset: max error ({n} points, RMS {rms:.1f} mm)",
        worst / 10,
        1.0,
        "cm",
    )
    for name, deg in (
        ("left", robot_profile.servo.left_deg),
        ("right", robot_profile.servo.right_deg),
    ):
        w, r, n = floor_errors_mm(TRUE_CAMERA, estimate, TRUE_CAMERA.servo.pan_rad(deg))
        row(
            f"floor points ≤ 1.5 m, {name} preset: max error ({n} points, RMS {r:.1f} mm)",
            w / 10,
            1.0,
            "cm",
        )
    t_true = floor_to_robot_of(TRUE_CAMERA, robot_profile)
    t_est = floor_to_robot_of(estimate, robot_profile)
    row(
        "T: foot point error",
        1000 * math.hypot(t_est.x_m - t_true.x_m, t_est.y_m - t_true.y_m),
        5.0,
        "mm",
    )
    row("T: angle error", abs(math.degrees(t_est.yaw_rad - t_true.yaw_rad)), 0.5, "°", ".3f")
    row("height error", 1000 * abs(estimate.mount.height_m - TRUE_CAMERA.mount.height_m), 3.0, "mm")
    row(
        "tilt error",
        abs(math.degrees(estimate.mount.tilt_rad - TRUE_CAMERA.mount.tilt_rad)),
        0.3,
        "°",
        ".3f",
    )
    for name, deg in (
        ("left", robot_profile.servo.left_deg),
        ("centre", centre),
        ("right", robot_profile.servo.right_deg),
    ):
        error = math.degrees(estimate.servo.pan_rad(deg) - TRUE_CAMERA.servo.pan_rad(deg))
        row(f"preset yaw error, {name} ({deg}°)", abs(error), 0.5, "°", ".3f")
    truth = true_motion_constants(bench_sim.sim.hardware)
    measured = results.motion.constants if results.motion is not None else None
    for field in (
        "forward_m_s_at_full",
        "backward_m_s_at_full",
        "spin_left_rad_s_at_full",
        "spin_right_rad_s_at_full",
        "deadband_duty",
        "response_s",
    ):
        true_value = float(getattr(truth, field))
        got = float(getattr(measured, field)) if measured is not None else math.nan
        relative = 100 * abs(got - true_value) / abs(true_value) if true_value else math.nan
        rows.append(
            (
                f"motion {field}: {got:.4f} (truth {true_value:.4f}, off by "
                f"{abs(got - true_value):.4f})",
                f"{relative:.2f} %",
                "< 2 %",
                "yes" if relative < 2 else "NO",
            )
        )
    if results.motion is not None and measured is not None:
        rows.extend(curvature_rows(truth, measured, results.motion.curvature_std_rad_per_m))
    rows.append(("(robot steps wall time)", f"{wall:.0f} s", "", ""))
    return rows


def curvature_rows(
    truth: MotionConstants, measured: MotionConstants, std_rad_per_m: float
) -> list[tuple[str, str, str, str]]:
    """Rows of the straight-line curvature κ [rad/m], judged by what it stands for.

    The issue's 2 % is on the speeds the robot's sides roll at. κ is not a speed: it is
    their difference, κ = 2 (v_r − v_l) / (W (v_r + v_l)) with W the effective track
    (2 v / ω from the speed v and the spin rate ω), a near-zero number (−0.17 to +0.23
    rad/m on the simulated robots; 0 for matched motors, where any error would be an
    infinite per cent). So κ gives the sides' speeds as v (1 ± κ W / 2), and its error
    puts each side's speed off by |Δκ| W / 2 of v: that is the figure held to 2 %. κ's
    own error is printed beside it in °/m (what dead reckoning's heading drifts by per
    metre driven) and in the runs' standard errors (the slip makes each run's turn a
    random walk about κ; information, no goal)."""
    kappa, true_kappa = measured.straight_curvature_rad_per_m, truth.straight_curvature_rad_per_m
    off = abs(kappa - true_kappa)
    spin = 0.5 * (truth.spin_left_rad_s_at_full + truth.spin_right_rad_s_at_full)
    track = 2.0 * truth.forward_m_s_at_full / spin
    sides = 100 * off * track / 2.0
    return [
        (
            f"motion right/left side speeds from the curvature: ±{50 * abs(kappa) * track:.2f} "
            f"% (truth ±{50 * abs(true_kappa) * track:.2f} %), each off by",
            f"{sides:.3f} %",
            "< 2 %",
            "yes" if sides < 2 else "NO",
        ),
        (
            f"motion straight_curvature_rad_per_m: {kappa:.4f} (truth {true_kappa:.4f}): "
            "heading drift off by",
            f"{math.degrees(off):.2f} °/m",
            "",
            "",
        ),
        (
            f"motion curvature: off by {off:.4f} rad/m, the runs' standard error "
            f"{std_rad_per_m:.4f} rad/m",
            f"{off / std_rad_per_m:.2f} σ",
            "",
            "",
        ),
    ]


def opencv_tutorial(files: list[str]) -> tuple[float, np.ndarray]:
    """OpenCV's calibration tutorial on the files: (RMS, K)."""
    objp = np.zeros((54, 3), np.float32)
    objp[:, :2] = np.indices((9, 6)).T.reshape(-1, 2) * 0.025
    obj, img = [], []
    size = (0, 0)
    for f in files:
        grey = cv2.imread(f, cv2.IMREAD_GRAYSCALE)
        if grey is None:
            continue
        size = (grey.shape[1], grey.shape[0])
        ok, corners = cv2.findChessboardCorners(grey, (9, 6))
        if not ok:
            continue
        criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.001)
        obj.append(objp)
        img.append(cv2.cornerSubPix(grey, corners, (11, 11), (-1, -1), criteria))
    rms, k, _, _, _ = cv2.calibrateCamera(obj, img, size, None, None)
    return float(rms), np.asarray(k)


def real_photographs(folder: str) -> list[tuple[str, str, str, str]]:
    """Rows of part 2."""
    files = sorted(glob.glob(str(Path(folder) / "left[0-9][0-9].jpg")))
    if not files:
        return [
            (
                "OpenCV sample views left01..14.jpg",
                f"not found in {folder}",
                "apt-get install opencv-doc",
                "",
            )
        ]
    board = Board("chessboard", 9, 6, 0.025)
    views = []
    for f in files:
        image = cv2.imread(f)
        found = (
            detect_board(np.asarray(image, np.uint8), board, Path(f).name)
            if image is not None
            else ""
        )
        if not isinstance(found, str):
            views.append(found)
    ours = calibrate_intrinsics(views)
    rms_cv, k_cv = opencv_tutorial(files)
    rows = [(f"views with the board: wizard {len(views)}, of {len(files)}", "", "", "")]
    for name, value in (
        ("fx", k_cv[0, 0]),
        ("fy", k_cv[1, 1]),
        ("cx", k_cv[0, 2]),
        ("cy", k_cv[1, 2]),
    ):
        mine = float(getattr(ours.intrinsics, name))
        relative = 100 * abs(mine - value) / value
        rows.append(
            (
                f"{name}: wizard {mine:.2f} px, OpenCV {value:.2f} px",
                f"{relative:.3f} %",
                "< 0.5 %",
                "yes" if relative < 0.5 else "NO",
            )
        )
    rows.append(
        (
            f"RMS: wizard {ours.rms_px:.3f} px, OpenCV tutorial {rms_cv:.3f} px",
            "",
            "≈ 0.41 px",
            "see note",
        )
    )
    bars = coverage([view_parameters(v) for v in views])
    rows.append(
        (
            "coverage bars X, Y, Size, Skew",
            " ".join(f"{100 * b.progress:.0f}%" for b in bars),
            "",
            "",
        )
    )
    return rows


def _quiet(args: list[str]) -> int:
    """``floorbot ARGS`` with its terminal output kept out of the table."""
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return floorbot(args)


def clean_comparison(seeds: list[int], duration_s: float) -> list[tuple[str, str, str, str]]:
    """Rows of part 3 (through the CLI, as a user runs it): per seed, the simulated robot of
    that seed calibrated with ``calibrate all --sim``, then a clean of that seed with the
    wizard's profile and with the shipped one."""
    import json

    rows: list[tuple[str, str, str, str]] = []
    totals = {"shipped": 0.0, "wizard": 0.0, "control": 0.0}
    with tempfile.TemporaryDirectory() as tmp:
        shipped = CameraProfile.from_file(SHIPPED)
        control = Path(tmp) / "control.yaml"
        i = shipped.intrinsics
        nudged = dataclasses.replace(i, fx=i.fx + 0.1, fy=i.fy + 0.1)
        dataclasses.replace(shipped, intrinsics=nudged, record=None).to_file(control)
        for seed in seeds:
            profile = Path(tmp) / f"camera-{seed}.yaml"
            start = time.perf_counter()
            status = _quiet(
                ["calibrate", "all", "--sim", "--seed", str(seed), "--out", str(profile)]
            )
            wall = time.perf_counter() - start
            rows.append(
                (
                    f"seed {seed}: `calibrate all --sim` exit status (wall {wall:.0f} s)",
                    str(status),
                    "0",
                    "yes" if status == 0 else "NO",
                )
            )
            if status == 0:
                rows.append(sim_k_row(seed, CameraProfile.from_file(profile)))
            coverage_pct = {}
            arms = (("shipped", SHIPPED), ("wizard", profile), ("control", control))
            for label, calibration in arms:
                out = Path(tmp) / f"{label}-{seed}"
                _quiet(
                    [
                        "clean",
                        "--sim",
                        "--seed",
                        str(seed),
                        "--duration",
                        str(duration_s),
                        "--calibration",
                        str(calibration),
                        "--out",
                        str(out),
                        "--no-progress",
                    ]
                )
                report = next(out.glob("*/report.json"))
                coverage_pct[label] = float(json.loads(report.read_text())["coverage_percent"])
                totals[label] += coverage_pct[label] / len(seeds)
            rows.append(
                (
                    f"seed {seed}: clean --sim coverage, {duration_s:.0f} s, wizard vs shipped "
                    "(control)",
                    f"{coverage_pct['wizard']:.1f} % vs {coverage_pct['shipped']:.1f} % "
                    f"({coverage_pct['control']:.1f} %)",
                    "",
                    "",
                )
            )
    noise = max(1.0, totals["shipped"] - totals["control"])
    rows.append(
        (
            f"mean over seeds {seeds}: wizard profile vs shipped (control)",
            f"{totals['wizard']:.1f} % vs {totals['shipped']:.1f} % ({totals['control']:.1f} %)",
            f"≥ −{noise:.1f} pt",
            "yes" if totals["wizard"] >= totals["shipped"] - noise else "NO",
        )
    )
    return rows


def sim_k_row(seed: int, made: CameraProfile) -> tuple[str, str, str, str]:
    """Part 3's row of K: the profile ``calibrate all --sim`` made against the simulator's
    own camera (the one ``clean --sim`` renders with), the largest of fx, fy, cx, cy's
    errors (information: part 1 holds the floor, not K, to its goals)."""
    truth, got = CameraProfile().intrinsics, made.intrinsics
    errors = {
        n: abs(float(getattr(got, n)) - float(getattr(truth, n))) for n in ("fx", "fy", "cx", "cy")
    }
    worst = max(errors, key=lambda n: errors[n])
    return (
        f"seed {seed}: its K against the simulator's camera, worst of fx, fy, cx, cy ({worst})",
        f"{errors[worst]:.2f} px",
        "",
        "",
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--images", default=OPENCV_SAMPLES, help="where left01..14.jpg are")
    parser.add_argument("--clean-s", type=float, default=600.0, help="simulated clean length [s]")
    parser.add_argument(
        "--clean-seeds",
        type=int,
        nargs="+",
        default=[0, 1],
        help="seeds of part 3 (each: a calibration and two cleans)",
    )
    parser.add_argument("--skip-clean", action="store_true")
    parser.add_argument("--save-profile", type=Path, help="keep part 1's calibrated profile")
    args = parser.parse_args()
    show("1. simulator truth", simulator_truth(args.seed, args.save_profile))
    show("2. real photographs (OpenCV sample views)", real_photographs(args.images))
    if not args.skip_clean:
        show(
            "3. a wizard-made profile in a simulated clean",
            clean_comparison(list(args.clean_seeds), float(args.clean_s)),
        )


def show(title: str, rows: list[tuple[str, str, str, str]]) -> None:
    """Print one section of the table (as soon as it is measured)."""
    print(f"\n{title}")
    width = max(len(r[0]) for r in rows)
    print(f"  {'what':<{width}}  {'measured':>22}  {'goal':>12}  met")
    for what, value, goal, met in rows:
        print(f"  {what:<{width}}  {value:>22}  {goal:>12}  {met}", flush=True)


if __name__ == "__main__":
    main()
