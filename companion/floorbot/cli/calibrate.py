"""``floorbot calibrate``: the calibration wizard (docs/calibration.md).

Steps: ``intrinsics`` (K and distortion from a chessboard or ChArUco board), ``floor``
(how image points map onto the floor, from a 21 cm white square laid on it), ``mount``
(where the camera sits on the robot, the square still on the floor), ``servo`` (the pan
presets' real yaw), ``motion`` (the motion constants of the robot profile), ``all`` (all
of them, in that order of need);
``targets`` (printable PDFs of the boards and the square) and ``check`` (the floor grid
drawn through the current profile on the live frame).

Sources: ``--images DIR`` (board photographs, non-interactive), ``--camera N|/dev/videoN|
FILE`` (a camera or a video file, with the live page), ``--sim`` (the simulator's camera
and robot, whose truth is known). The robot steps need the robot: ``--port`` with
``--camera``, or ``--sim``. Nothing is written unless every step asked for succeeded; a
profile replaced is kept as a backup beside it.
"""

from __future__ import annotations

import argparse
import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray
from rich.console import Console
from rich.table import Table

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.camera_file import write_text_with_backup, write_with_backup
from floorbot.calibration.coverage import (
    coverage,
    enough_failures,
    is_near_duplicate,
    view_parameters,
)
from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.intrinsics import (
    Board,
    BoardView,
    IntrinsicsCalibration,
    board_size_problem,
    calibrate_intrinsics,
    detect_board,
    pattern_seen,
    wrong_size_message,
)
from floorbot.calibration.results import Results, updated_camera_profile, updated_robot_profile
from floorbot.calibration.wizard import ROBOT_STEPS, run_robot_steps
from floorbot.errors import FloorbotError
from floorbot.robot_profile import RobotProfile
from floorbot.sim.world.model import FLOOR_MATERIALS

DEFAULT_CAMERA_PROFILE = Path("calibration") / "camera.yaml"
DEFAULT_ROBOT_PROFILE = Path("calibration") / "robot.yaml"
STEPS = ("intrinsics", "floor", "mount", "servo", "motion", "all", "targets", "check")
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")
SIM_VIEWS = 20


def register(subparsers: Any) -> None:
    """Add the ``calibrate`` subcommand."""
    parser = subparsers.add_parser(
        "calibrate",
        help="calibrate the camera and the robot (intrinsics, floor, mount, servo, motion)",
        description=__doc__.split("\n\n")[1] + "\n\n" + __doc__.split("\n\n")[2],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("step", choices=STEPS, metavar="STEP", help="one of: " + ", ".join(STEPS))
    source = parser.add_mutually_exclusive_group()
    source.add_argument(
        "--camera",
        metavar="N|/dev/videoN|FILE",
        help="a camera (index or device) or a video file (the live page shows it)",
    )
    source.add_argument(
        "--images",
        type=Path,
        metavar="DIR",
        help="a folder of board photographs (intrinsics; non-interactive)",
    )
    source.add_argument(
        "--sim",
        action="store_true",
        help="the simulator's camera and robot (their true parameters are known)",
    )
    parser.add_argument("--port", help="the robot's serial port (the robot steps, with --camera)")
    board = parser.add_argument_group("the board (intrinsics)")
    board.add_argument(
        "--board",
        default="9x6",
        metavar="COLSxROWS",
        help="INNER corners of the board, columns x rows: a chessboard of 10x7 "
        "squares has 9x6 inner corners (default 9x6)",
    )
    board.add_argument(
        "--square-mm",
        type=float,
        default=25.0,
        metavar="MM",
        help="side of one square in millimetres (default 25)",
    )
    board.add_argument(
        "--board-type",
        choices=("chessboard", "charuco"),
        default="chessboard",
        help="chessboard (default) or charuco (markers of --marker-mm)",
    )
    board.add_argument(
        "--marker-mm",
        type=float,
        default=18.0,
        metavar="MM",
        help="ChArUco marker side in millimetres (default 18)",
    )
    files = parser.add_argument_group("files")
    files.add_argument(
        "--out",
        type=Path,
        metavar="FILE",
        help=f"camera profile to write (default {DEFAULT_CAMERA_PROFILE}; for "
        "targets: the folder for the PDFs)",
    )
    files.add_argument(
        "--profile",
        type=Path,
        metavar="FILE",
        help="camera profile to start from (default: --out if it exists, else "
        f"{DEFAULT_CAMERA_PROFILE}, else the default camera)",
    )
    files.add_argument(
        "--robot",
        type=Path,
        metavar="FILE",
        help=f"robot profile (default {DEFAULT_ROBOT_PROFILE} if present)",
    )
    files.add_argument(
        "--robot-out",
        type=Path,
        metavar="FILE",
        help="where the measured motion constants are written (default: the "
        "--robot file; with --sim: beside --out, NAME.robot.yaml)",
    )
    files.add_argument(
        "--save-views",
        type=Path,
        metavar="DIR",
        help="keep the board views taken here (solve them again with --images)",
    )
    sim = parser.add_argument_group("simulation (with --sim)")
    sim.add_argument("--seed", type=int, default=0, help="seed of all randomness (default 0)")
    sim.add_argument(
        "--sim-floor",
        choices=FLOOR_MATERIALS,
        default="wood",
        help="the simulated floor under the squares (default wood)",
    )
    sim.add_argument(
        "--sim-camera",
        type=Path,
        metavar="FILE",
        help="the simulated robot's TRUE camera (default: the simulator's own)",
    )
    live = parser.add_argument_group("live page")
    live.add_argument("--no-page", action="store_true", help="no web page, the terminal only")
    live.add_argument(
        "--page-port",
        type=int,
        default=0,
        metavar="N",
        help="port of the page on 127.0.0.1 (default: any free one)",
    )
    parser.set_defaults(handler=run)


def parse_board(args: argparse.Namespace) -> Board:
    """The board the arguments describe; FloorbotError with what to type otherwise."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", args.board)
    if match is None:
        raise FloorbotError(
            f"--board {args.board!r}: expected COLSxROWS of INNER corners, "
            "e.g. --board 9x6 for a chessboard of 10x7 squares"
        )
    cols, rows = int(match.group(1)), int(match.group(2))
    if cols < 2 or rows < 2:
        raise FloorbotError(f"--board {args.board}: at least 2x2 inner corners")
    if not (args.square_mm > 0 and math.isfinite(args.square_mm)):
        raise FloorbotError(f"--square-mm {args.square_mm}: expected the square's side in mm, > 0")
    if args.board_type == "charuco" and not 0 < args.marker_mm < args.square_mm:
        raise FloorbotError(
            f"--marker-mm {args.marker_mm}: expected a marker smaller than the "
            f"square ({args.square_mm} mm)"
        )
    return Board(args.board_type, cols, rows, args.square_mm / 1000.0, args.marker_mm / 1000.0)


def run(args: argparse.Namespace) -> int:
    """Run the step the arguments ask for."""
    console = Console()
    if args.step == "targets":
        from floorbot.calibration.targets import write_targets

        folder = args.out or Path("targets")
        for path in write_targets(folder, parse_board(args)):
            console.print(f"wrote {path}", soft_wrap=True, highlight=False)
        return 0
    base = load_base_profile(args)
    robot_profile = load_robot_profile(args.robot)
    if args.step == "check":
        from floorbot.cli.calibrate_live import run_check

        return run_check(args, base, robot_profile, console)
    steps = list(ROBOT_STEPS) if args.step == "all" else [args.step]
    wants_intrinsics = args.step in ("intrinsics", "all")
    robot_steps = [s for s in steps if s in ROBOT_STEPS]
    if robot_steps and not args.sim and (args.port is None or args.camera is None):
        raise FloorbotError(
            f"`floorbot calibrate {args.step}` drives the robot: give --port PORT and --camera "
            "N (or --sim for the simulated robot)"
        )
    if args.images is not None and args.step != "intrinsics":
        raise FloorbotError("--images is for `calibrate intrinsics` (board photographs)")
    if args.step != "intrinsics" and not (args.sim or args.camera is not None):
        raise FloorbotError(f"`floorbot calibrate {args.step}` needs --sim or --camera")
    results = Results()
    camera = base
    if wants_intrinsics:
        board = parse_board(args)
        results.intrinsics = intrinsics_step(args, board, console)
        camera = updated_camera_profile(
            camera, robot_profile, Results(intrinsics=results.intrinsics)
        )
    if robot_steps:
        run_robot(args, camera, robot_profile, robot_steps, results, console)
    final = updated_camera_profile(base, robot_profile, results)
    report(results, console)
    write_outputs(args, final, robot_profile, results, console)
    return 0


def load_base_profile(args: argparse.Namespace) -> CameraProfile:
    """The camera profile the run starts from (see --profile)."""
    for path in (
        args.profile,
        args.out if args.step != "targets" else None,
        DEFAULT_CAMERA_PROFILE,
    ):
        if path is not None and (path == args.profile or Path(path).is_file()):
            if not Path(path).is_file():
                raise FloorbotError(f"camera profile {path}: no such file")
            return CameraProfile.from_file(path)
    return CameraProfile()


def load_robot_profile(path: Path | None) -> RobotProfile:
    """The robot profile asked for, calibration/robot.yaml, or the seed's."""
    if path is not None:
        if not path.is_file():
            raise FloorbotError(f"robot profile {path}: no such file")
        return RobotProfile.from_file(path)
    if DEFAULT_ROBOT_PROFILE.is_file():
        return RobotProfile.from_file(DEFAULT_ROBOT_PROFILE)
    return RobotProfile()


# --- intrinsics ---------------------------------------------------------------------


def intrinsics_step(
    args: argparse.Namespace, board: Board, console: Console
) -> IntrinsicsCalibration:
    """K and the distortion from --images, --sim or the live --camera."""
    if args.images is not None:
        return intrinsics_from_folder(args.images, board, console)
    if args.sim:
        return intrinsics_from_sim(args, board, console)
    from floorbot.cli.calibrate_live import live_intrinsics

    return live_intrinsics(args, board, console)


def image_files(folder: Path) -> list[Path]:
    """The images in ``folder`` by name; FloorbotError when there are none."""
    if not folder.is_dir():
        raise FloorbotError(f"--images {folder}: no such folder")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES)
    if not files:
        raise FloorbotError(
            f"--images {folder}: no images there (expected "
            f"{', '.join(IMAGE_SUFFIXES)} files of the board)"
        )
    return files


def intrinsics_from_folder(folder: Path, board: Board, console: Console) -> IntrinsicsCalibration:
    """Detect the board in every image of ``folder`` and calibrate (non-interactive)."""
    files = image_files(folder)
    images: list[tuple[Path, NDArray[np.uint8]]] = []
    for path in files:
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        if image is None:
            raise FloorbotError(f"{path}: not an image OpenCV can read (remove it from the folder)")
        images.append((path, np.asarray(image, dtype=np.uint8)))
    sizes: dict[tuple[int, int], list[str]] = {}
    for path, image in images:
        sizes.setdefault((image.shape[1], image.shape[0]), []).append(path.name)
    if len(sizes) > 1:
        groups = sorted(sizes.items(), key=lambda item: -len(item[1]))
        listed = "; ".join(
            f"{w}x{h}: {', '.join(n[:2])}{' ...' if len(n) > 2 else ''}" for (w, h), n in groups[:3]
        )
        if len(groups) > 3:
            listed += f"; {len(groups) - 3} more sizes"
        raise FloorbotError(
            f"--images {folder}: the images are of different sizes ({listed}): "
            "calibrate one camera resolution at a time"
        )
    views: list[BoardView] = []
    failed: list[tuple[Path, NDArray[np.uint8], str]] = []
    for path, image in images:
        found = detect_board(image, board, path.name)
        if isinstance(found, str):
            failed.append((path, image, found))
        else:
            views.append(found)
    for path, _, why in failed:
        console.print(f"  {path.name}: {why}", highlight=False, soft_wrap=True)
    if not views:
        raise FloorbotError(_no_board_message(folder, board, failed))
    larger = board_size_problem(next(img for p, img in images if p.name == views[0].name), board)
    if larger is not None:
        raise FloorbotError(larger)
    check_view_variety(views)
    console.print(f"board found in {len(views)} of {len(images)} images")
    return calibrate_intrinsics(views)


def _no_board_message(
    folder: Path, board: Board, failed: list[tuple[Path, NDArray[np.uint8], str]]
) -> str:
    """The line when no image shows the board: its real size if most images agree."""
    if board.kind == "chessboard":
        seen = [pattern_seen(image) for _, image, _ in failed[:8]]
        counted = [s for s in seen if s is not None]
        if counted:
            common = max(set(counted), key=counted.count)
            if counted.count(common) * 2 >= len(seen) and common != (
                max(board.pattern),
                min(board.pattern),
            ):
                return wrong_size_message(common, board)
    return (
        f"--images {folder}: no {board.label} found in any image (is --board the count of "
        "INNER corners, e.g. 9x6 for 10x7 squares? the whole board in view, sharp?)"
    )


def check_view_variety(views: list[BoardView]) -> None:
    """FloorbotError when the views cannot calibrate: all alike, or all in one spot."""
    params = [view_parameters(v) for v in views]
    distinct: list[tuple[float, float, float, float]] = []
    for p in params:
        if not is_near_duplicate(p, distinct):
            distinct.append(p)
    if len(distinct) < 3 and len(views) >= 3:
        raise FloorbotError(
            f"the {len(views)} views are all alike (the board in the same place "
            "at the same angle): take views with the board in the corners of the "
            "picture, nearer and farther, and tilted"
        )
    bars = coverage(params)
    if bars[0].progress < 0.25 and bars[1].progress < 0.25 and len(views) >= 3:
        raise FloorbotError(
            "the board is in one part of the picture in every view: move it to "
            "the corners and edges of the picture too"
        )


def intrinsics_from_sim(
    args: argparse.Namespace, board: Board, console: Console
) -> IntrinsicsCalibration:
    """Board views rendered through the simulator's true camera, then calibrated."""
    from floorbot.calibration.sim_rig import board_poses, render_board

    truth = sim_true_camera(args)
    rng = np.random.default_rng([args.seed, 0xB0A2D])
    views: list[BoardView] = []
    for k, pose in enumerate(board_poses(truth, board, SIM_VIEWS, rng)):
        found = detect_board(render_board(truth, board, pose, rng), board, f"sim view {k + 1}")
        if not isinstance(found, str):
            views.append(found)
    console.print(f"simulated board views: the board found in {len(views)} of {SIM_VIEWS}")
    if args.save_views is not None:
        console.print("(--save-views keeps the live wizard's views; --sim renders them anew)")
    return calibrate_intrinsics(views)


def sim_true_camera(args: argparse.Namespace) -> CameraProfile:
    """The simulated robot's true camera: --sim-camera, else the simulator's default."""
    if args.sim_camera is not None:
        if not args.sim_camera.is_file():
            raise FloorbotError(f"--sim-camera {args.sim_camera}: no such file")
        return CameraProfile.from_file(args.sim_camera)
    return CameraProfile()


# --- the robot steps ----------------------------------------------------------------


def run_robot(
    args: argparse.Namespace,
    camera: CameraProfile,
    robot_profile: RobotProfile,
    steps: list[str],
    results: Results,
    console: Console,
) -> None:
    """The robot steps on the simulated bench or on the robot."""
    say: Callable[[str], None] = lambda text: console.print(text, highlight=False)  # noqa: E731
    if args.sim:
        from floorbot.calibration.sim_rig import open_sim_bench

        bench_sim = open_sim_bench(sim_true_camera(args), robot_profile, args.seed, args.sim_floor)
        try:
            bench = bench_sim.bench(camera, robot_profile, say=say)
            run_robot_steps(bench, steps, results)
        finally:
            bench_sim.close()
        return
    from floorbot.cli.calibrate_live import run_robot_live

    run_robot_live(args, camera, robot_profile, steps, results, console)


# --- output -------------------------------------------------------------------------


def report(results: Results, console: Console) -> None:
    """What was measured, as tables."""
    if results.intrinsics is not None:
        r = results.intrinsics
        i = r.intrinsics
        table = Table(title=f"intrinsics: {len(r.views)} views, RMS {r.rms_px:.3f} px")
        for column in ("parameter", "value", "1.96 σ", "1.96 σ / value"):
            table.add_column(column, justify="right")
        for name in ("fx", "fy", "cx", "cy"):
            value = float(getattr(i, name))
            table.add_row(
                name,
                f"{value:.2f} px",
                f"{1.96 * r.std[name]:.2f} px",
                f"{100 * r.relative_uncertainty(name):.2f} %",
            )
        for k, name in enumerate(("k1", "k2", "p1", "p2", "k3")):
            table.add_row(name, f"{i.dist[k]:+.5f}", f"{1.96 * r.std[name]:.5f}", "")
        console.print(table)
        worst = sorted(zip(r.per_view_rms_px, (v.name for v in r.views), strict=True), reverse=True)
        console.print(
            "worst views: " + ", ".join(f"{n} {e:.2f} px" for e, n in worst[:3]), highlight=False
        )
        for name, error, rms_with in r.dropped:
            console.print(
                f"dropped {name or 'a view'}: {error:.2f} px, its corners disagree with the "
                f"other views (RMS {rms_with:.3f} px with it); retake it if it matters",
                highlight=False,
            )
        params = [view_parameters(v) for v in r.views]
        failures = enough_failures(len(r.views), r, coverage(params))
        if failures:
            console.print(
                "not yet 'enough' by the rule (docs/calibration.md): " + "; ".join(failures),
                highlight=False,
            )
    if results.floor is not None:
        f = results.floor
        c = f.camera
        table = Table(
            title=f"floor (phase 1): {len(f.placements)} placements, RMS {f.rms_px:.3f} px; "
            f"height {100 * c.height_m:.2f} cm, tilt {math.degrees(c.tilt_rad):.2f}°, "
            f"roll {math.degrees(c.roll_rad):.2f}°"
        )
        for column in ("placement", "distance", "sides [mm]", "angles [°]", "floor error"):
            table.add_column(column, justify="right")
        for k, p in enumerate(f.placements):
            table.add_row(
                str(k + 1),
                f"{p.distance_m:.2f} m",
                " ".join(f"{1000 * s:.1f}" for s in p.side_lengths_m),
                " ".join(f"{a:.1f}" for a in p.corner_angles_deg),
                f"{p.floor_error_mm:.2f} mm",
            )
        console.print(table)
    if results.mount is not None:
        t = results.mount
        console.print(
            f"mount (phase 2): camera yaw {math.degrees(t.yaw_rad):+.2f}° at the centre "
            f"preset, foot point ({1000 * t.x_m:.1f}, {1000 * t.y_m:.1f}) mm, residual "
            f"{t.residual_mm:.2f} mm over {t.motions} motions",
            highlight=False,
        )
    if results.presets is not None:
        for preset in results.presets:
            console.print(
                f"servo {preset.servo_deg}°: camera yaw {math.degrees(preset.yaw_rad):+.2f}° "
                f"({preset.squares} square(s))",
                highlight=False,
            )
    if results.motion is not None:
        m = results.motion.constants
        spread = results.motion.curvature_std_rad_per_m
        within = "" if math.isnan(spread) else f" ± {spread:.3f}"
        console.print(
            f"motion: forward {m.forward_m_s_at_full:.3f} m/s, backward "
            f"{m.backward_m_s_at_full:.3f} m/s, spin left {m.spin_left_rad_s_at_full:.3f} rad/s, "
            f"right {m.spin_right_rad_s_at_full:.3f} rad/s at full duty; dead band "
            f"{m.deadband_duty:.3f}; curvature {m.straight_curvature_rad_per_m:+.3f}{within} "
            "rad/m; "
            f"response {1000 * m.response_s:.0f} ms",
            highlight=False,
        )
    for note in results.notes:
        console.print(f"[yellow]note:[/] {note}", highlight=False, soft_wrap=True)


def write_outputs(
    args: argparse.Namespace,
    profile: CameraProfile,
    robot: RobotProfile,
    results: Results,
    console: Console,
) -> None:
    """Write the camera profile (and the robot profile, if motion ran), keeping backups."""
    out = args.out or DEFAULT_CAMERA_PROFILE
    if not out.parent.is_dir():
        raise FloorbotError(f"--out {out}: the folder {out.parent} does not exist")
    camera_steps = [s for s in results.steps if s != "motion"]
    if camera_steps:
        backup = write_with_backup(profile, out)
        console.print(f"camera profile: {out}", soft_wrap=True, highlight=False)
        if backup is not None:
            console.print(f"  (the one it replaced: {backup})", soft_wrap=True, highlight=False)
    if results.motion is not None:
        if args.robot_out is not None:
            target = args.robot_out
        elif args.sim:
            target = out.with_name(f"{out.stem}.robot.yaml")
        else:
            target = args.robot or DEFAULT_ROBOT_PROFILE
        updated = updated_robot_profile(robot, results)
        backup = write_text_with_backup(target, _robot_text(updated))
        console.print(
            f"robot profile (motion constants): {target}", soft_wrap=True, highlight=False
        )
        if backup is not None:
            console.print(f"  (the one it replaced: {backup})", soft_wrap=True, highlight=False)


def _robot_text(profile: RobotProfile) -> str:
    from floorbot.fileformat import dump_yaml

    return dump_yaml(profile.to_dict())


__all__ = ["CalibrationError", "register", "run"]
