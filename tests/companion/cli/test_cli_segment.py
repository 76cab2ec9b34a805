"""``floorbot segment``: masks and overlays of the user's own photos, any size and kind."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from floorbot.cli.main import main


def read(path: Path) -> np.ndarray:
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image is not None, path
    return np.asarray(image)


def floor_photo(shape: tuple[int, int] = (120, 160)) -> np.ndarray:
    """A beige floor below, a dark wall above."""
    rng = np.random.default_rng(3)
    image = np.empty((*shape, 3), dtype=np.float64)
    image[:] = (150.0, 165.0, 185.0)
    image[: shape[0] // 3] = (60.0, 70.0, 90.0)
    image += rng.normal(0.0, 2.0, image.shape)
    return np.clip(np.rint(image), 0, 255).astype(np.uint8)


def test_segment_writes_masks_and_overlays_at_the_input_size(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    photos = tmp_path / "photos"
    photos.mkdir()
    colour = floor_photo()
    cv2.imwrite(str(photos / "room.jpg"), colour)
    grey = cv2.cvtColor(floor_photo((90, 1000)), cv2.COLOR_BGR2GRAY)  # wide: segmented smaller
    cv2.imwrite(str(photos / "grey.png"), grey)
    alpha = cv2.cvtColor(colour, cv2.COLOR_BGR2BGRA)
    alpha[:, :10, 3] = 0  # a transparent strip
    cv2.imwrite(str(tmp_path / "alpha.png"), alpha)
    out = tmp_path / "out"
    assert main(["segment", str(photos), str(tmp_path / "alpha.png"), "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert "no --calibration: the horizon step" in said
    for name, shape in (
        ("room", colour.shape[:2]),
        ("grey", grey.shape),
        ("alpha", colour.shape[:2]),
    ):
        mask = read(out / f"{name}.mask.png")
        overlay = read(out / f"{name}.overlay.png")
        assert mask.shape == shape and overlay.shape[:2] == shape
        assert set(np.unique(mask)) <= {0, 127, 255}
        assert (mask[-5:, shape[1] // 2] == 255).all()  # the floor in front
        assert (mask[:5] != 255).all()  # not the wall
    alpha_mask = read(out / "alpha.mask.png")
    assert (alpha_mask[:, :10] == 127).all()


def test_segment_with_a_calibration_uses_the_horizon(tmp_path: Path) -> None:
    from floorbot.calibration.camera import CameraProfile

    profile = tmp_path / "camera.yaml"
    CameraProfile().to_file(profile)
    cv2.imwrite(str(tmp_path / "a.png"), floor_photo((240, 320)))
    assert main(["segment", str(tmp_path / "a.png"), "--calibration", str(profile),
                 "--out", str(tmp_path)]) == 0  # fmt: skip
    mask = read(tmp_path / "a.mask.png")
    assert (mask[:20] != 255).all()  # the default camera's sky


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        (lambda d: d / "missing.png", "no such file or folder"),
        (lambda d: (d / "empty").mkdir() or d / "empty", "no image in this folder"),
        (lambda d: (d / "notes.png").write_text("hello") and d / "notes.png", "not an image"),
    ],
)
def test_segment_bad_input_is_one_clear_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], make: object, expected: str
) -> None:
    path = make(tmp_path)  # type: ignore[operator]
    assert main(["segment", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert expected in err and "Traceback" not in err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())
