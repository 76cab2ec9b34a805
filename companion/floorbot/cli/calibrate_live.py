"""The interactive parts of ``floorbot calibrate``: the live intrinsics session on a camera
or a video file, the robot steps on the robot, and ``check``, each with the live page
(:mod:`floorbot.live`) and the same figures in the terminal."""

from __future__ import annotations

import argparse
import contextlib
import math
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import cv2
import numpy as np
from numpy.typing import NDArray
from rich.console import Console
from rich.live import Live
from rich.table import Table

from floorbot.calibration.camera import CameraProfile
from floorbot.calibration.floor import CalibrationError
from floorbot.calibration.grid import draw_floor_grid, draw_squares
from floorbot.calibration.intrinsics import (
    PARAMETERS,
    Board,
    IntrinsicsCalibration,
    intrinsic_value,
)
from floorbot.calibration.intrinsics_session import IntrinsicsSession, SessionStatus, overlay
from floorbot.calibration.pinhole import CameraOnFloor
from floorbot.calibration.results import Results
from floorbot.calibration.robot_steps import Bench
from floorbot.calibration.tracking import FloorView, corners_of
from floorbot.calibration.wizard import run_robot_steps
from floorbot.errors import FloorbotError, HardwareFaultError
from floorbot.live import BarsPanel, ImagePanel, LinesPanel, LivePage, ValuesPanel
from floorbot.robot_profile import RobotProfile
from floorbot.vision.camera_source import FrameSource
from floorbot.vision.footage import ImageFolder, VideoFile, open_camera

Frame = NDArray[np.uint8]
PAGE_PERIOD_S = 0.1


def open_source(spec: str) -> tuple[FrameSource, float | None]:
    """A frame source for ``--camera`` (:func:`floorbot.vision.footage.open_camera`: an
    index, a device path, a video file or a folder of images, the footage's every frame in
    turn); and the footage's frame rate [1/s] (None for a live camera: its frames are timed
    by the wall)."""
    source = open_camera(spec, size=None, realtime=False)
    fps = source.fps if isinstance(source, VideoFile | ImageFolder) else None
    return source, fps


def frames_of(source: FrameSource, fps: float | None) -> Iterator[Frame]:
    """The frames of ``source`` until a video (``fps`` given) ends; a live camera that
    stops delivering raises its HardwareFaultError."""
    while True:
        try:
            yield source.grab()
        except HardwareFaultError:
            if fps is None:
                raise
            return  # the video is over


@contextmanager
def live_page(args: argparse.Namespace, title: str, console: Console) -> Iterator[LivePage | None]:
    """The page (unless --no-page), its URL printed; closed at the end."""
    if args.no_page:
        yield None
        return
    page = LivePage(title, port=args.page_port)
    try:
        page.start()
    except OSError as exc:
        raise FloorbotError(
            f"--page-port {args.page_port}: cannot serve the page ({exc.strerror})"
        ) from exc
    console.print(f"live page: {page.url}", highlight=False, soft_wrap=True)
    try:
        yield page
    finally:
        page.close()


# --- intrinsics ---------------------------------------------------------------------


def bars_table(status: SessionStatus) -> Table:
    """The coverage bars and the rule, for the terminal."""
    table = Table(title=f"{status.views} views — {status.message}", show_header=False)
    for bar in status.bars:
        filled = round(20 * bar.progress)
        table.add_row(bar.name, "█" * filled + "·" * (20 - filled), f"{100 * bar.progress:3.0f} %")
    if status.calibration is not None:
        c = status.calibration
        table.add_row("RMS", f"{c.rms_px:.3f} px", "")
    for line in status.failures[:4]:
        table.add_row("", line, "")
    if status.solver_error:
        table.add_row("solver", status.solver_error, "")
    return table


def uncertainty_values(calibration: IntrinsicsCalibration | None) -> dict[str, str]:
    """Each parameter ± 1.96 σ, for the page."""
    if calibration is None:
        return {"solution": "none yet (3 views at least)"}
    out = {"RMS": f"{calibration.rms_px:.3f} px over {len(calibration.views)} views"}
    if calibration.dropped:
        out["dropped"] = ", ".join(
            f"{n or 'a view'} ({e:.2f} px)" for n, e, _ in calibration.dropped
        )
    for name in PARAMETERS:
        value = intrinsic_value(calibration.intrinsics, name)
        unit = " px" if name in ("fx", "fy", "cx", "cy") else ""
        relative = ""
        if name in ("fx", "fy", "cx", "cy"):
            relative = f" ({100 * calibration.relative_uncertainty(name):.2f} %)"
        out[name] = f"{value:.4g} ± {1.96 * calibration.std[name]:.2g}{unit}{relative}"
    return out


def live_intrinsics(
    args: argparse.Namespace, board: Board, console: Console
) -> IntrinsicsCalibration:
    """The interactive session on ``--camera`` until "enough", the finish button, Ctrl-C
    or the end of the video; then the final solve."""
    source, fps = open_source(args.camera)
    save_dir = args.save_views or Path(f"calibration-views-{time.strftime('%Y%m%d-%H%M%S')}")
    session = IntrinsicsSession(board, save_dir)
    requests: list[str] = []
    with live_page(args, "floorbot calibrate intrinsics", console) as page:
        panels = None
        if page is not None:
            panels = intrinsics_panels(page)
            page.buttons(
                "actions",
                "Actions",
                [("undo", "Undo the last view"), ("finish", "Finish and solve")],
                requests.append,
            )
        console.print(
            f"show the {board.label} to the camera; views are taken when it is held "
            f"still; they are saved in {save_dir}",
            highlight=False,
            soft_wrap=True,
        )
        frames = 0
        start = time.monotonic()
        last_page = -math.inf
        with Live(console=console, auto_refresh=False, transient=False) as terminal:
            try:
                for frame in frames_of(source, fps):
                    now = frames / fps if fps is not None else time.monotonic() - start
                    frames += 1
                    view, decision = session.offer(frame, now)
                    if decision.take:
                        console.print(f"view {len(session.views)} taken", highlight=False)
                    while requests:
                        action = requests.pop(0)
                        if action == "undo" and session.undo():
                            console.print(f"undone: {len(session.views)} views", highlight=False)
                        elif action == "finish":
                            raise StopIteration
                    status = session.status()
                    if time.monotonic() - last_page >= PAGE_PERIOD_S or fps is not None:
                        last_page = time.monotonic()
                        terminal.update(bars_table(status), refresh=True)
                        if panels is not None:
                            show_status(panels, overlay(frame, board, view), status)
                    if status.enough:
                        console.print("enough views: solving", highlight=False)
                        break
            except (StopIteration, KeyboardInterrupt):
                console.print(
                    f"stopped: solving the {len(session.views)} views taken", highlight=False
                )
            finally:
                source.close()
        try:
            result = session.finish()
        except CalibrationError as exc:
            raise FloorbotError(
                f"{exc} (the {len(session.views)} views are kept in {save_dir}: "
                "add views and solve them with floorbot calibrate intrinsics "
                f"--images {save_dir})"
            ) from exc
        if panels is not None:
            show_status(panels, None, session.status())
    return result


IntrinsicsPanels = tuple[ImagePanel, BarsPanel, ValuesPanel, ValuesPanel, LinesPanel]


def intrinsics_panels(page: LivePage) -> IntrinsicsPanels:
    """The intrinsics session's panels on ``page`` (frame, coverage, views, parameters,
    what is still missing), for :func:`show_status`."""
    return (
        page.image("frame", "Camera: the board as detected"),
        page.bars("coverage", "Coverage (ROS camera_calibration's bars)"),
        page.values("views", "Views"),
        page.values("uncertainty", "Parameters (± 1.96 σ)"),
        page.lines("enough", "Still missing for 'enough'"),
    )


def show_status(panels: IntrinsicsPanels, frame: Frame | None, status: SessionStatus) -> None:
    """Update the page's panels."""
    image, bars, views, uncertainty, enough = panels
    if frame is not None:
        image.update_frame(frame)
    bars.update([(b.name, b.progress, f"{100 * b.progress:.0f} %") for b in status.bars])
    views.update({"views taken": status.views, "now": status.message})
    uncertainty.update(uncertainty_values(status.calibration))
    lines = list(status.failures) or ["enough: the views calibrate the camera"]
    if status.solver_error:
        lines.append(f"solver: {status.solver_error}")
    enough.update(lines)


# --- the robot steps on the robot ---------------------------------------------------


def run_robot_live(
    args: argparse.Namespace,
    camera: CameraProfile,
    robot_profile: RobotProfile,
    steps: list[str],
    results: Results,
    console: Console,
) -> None:
    """The robot steps on the robot (--port, --camera), the page showing each frame."""
    from floorbot.clock import WallClock
    from floorbot.link.robot import Robot
    from floorbot.link.transport import SerialTransport

    source, fps = open_source(args.camera)
    if fps is not None:
        source.close()
        raise FloorbotError("the robot steps need a live camera on the robot, not a video file")
    clock = WallClock()
    robot = Robot(
        lambda: SerialTransport(args.port), clock, firmware=robot_profile.firmware_settings()
    )
    with live_page(args, f"floorbot calibrate {args.step}", console) as page:
        image = page.image("frame", "Camera: the squares found") if page is not None else None
        notes = page.lines("steps", "Steps") if page is not None else None
        said: list[str] = []

        def say(text: str) -> None:
            console.print(text, highlight=False, soft_wrap=True)
            said.append(text)
            if notes is not None:
                notes.update(said[-12:])

        def ask(text: str) -> None:
            say(text)
            with contextlib.suppress(EOFError):  # no terminal to answer from: go on
                console.input("")

        def on_frame(frame: Frame, view: FloorView) -> None:
            if image is not None:
                # the squares found and the floor grid, through the profile believed now
                belief = bench.camera
                m = belief.mount
                floor = CameraOnFloor(m.height_m, m.tilt_rad, m.roll_rad)
                corners = [corners_of([s]) for s in view.squares]
                shown = draw_squares(
                    frame, belief, corners, floor.floor_to_image(belief.intrinsics.K)
                )
                shown = draw_floor_grid(shown, belief, belief.servo.pan_rad(robot.servo_deg))
                cv2.putText(
                    shown,
                    f"{len(view.squares)} square(s)",
                    (10, 24),
                    cv2.FONT_HERSHEY_SIMPLEX,
                    0.7,
                    (0, 255, 0),
                    2,
                )
                image.update_frame(shown)

        try:
            robot.connect()
            bench = Bench(
                robot, source, clock, camera, robot_profile, say=say, ask=ask, on_frame=on_frame
            )
            run_robot_steps(bench, steps, results)
        finally:
            try:
                robot.stop()
            finally:
                robot.close()
                source.close()


# --- check --------------------------------------------------------------------------


def run_check(
    args: argparse.Namespace, profile: CameraProfile, robot_profile: RobotProfile, console: Console
) -> int:
    """The floor grid (10 cm) through ``profile`` on the frame: from the simulated bench
    (one frame, written to --out or check.png) or live on --camera until Ctrl-C."""
    pan = profile.servo.pan_rad(robot_profile.servo.centre_deg)
    out = args.out if args.out is not None and args.out.suffix.lower() == ".png" else None
    if args.sim:
        from floorbot.calibration.sim_rig import open_sim_bench
        from floorbot.cli.calibrate import sim_true_camera

        bench = open_sim_bench(sim_true_camera(args), robot_profile, args.seed, args.sim_floor)
        try:
            bench.robot.look("centre")
            bench.robot.wait_pan_settled(3.0)
            bench.robot.wait(0.3)
            frame = bench.frames.grab()
        finally:
            bench.close()
        target = out or Path("check.png")
        shown = draw_floor_grid(frame, profile, pan)
        if not cv2.imwrite(str(target), shown):
            raise FloorbotError(f"cannot write {target}")
        console.print(
            f"the floor grid through the profile, on the simulated camera: {target}",
            highlight=False,
            soft_wrap=True,
        )
        return 0
    if args.camera is None:
        raise FloorbotError("`floorbot calibrate check` needs --camera N (or --sim)")
    source, fps = open_source(args.camera)
    last: Frame | None = None
    with live_page(args, "floorbot calibrate check", console) as page:
        image = page.image("frame", "The floor grid (10 cm) through the profile") if page else None
        console.print(
            "the 10 cm floor grid is drawn through the profile: its lines should lie "
            "on the floor's tiles or a tape measure; Ctrl-C to stop",
            highlight=False,
        )
        try:
            for frame in frames_of(source, fps):
                last = draw_floor_grid(frame, profile, pan)
                if image is not None:
                    image.update_frame(last)
                if fps is not None:
                    time.sleep(1.0 / fps)
        except KeyboardInterrupt:
            pass
        finally:
            source.close()
    if out is not None and last is not None:
        cv2.imwrite(str(out), last)
        console.print(f"last frame with the grid: {out}", highlight=False, soft_wrap=True)
    return 0
