"""``floorbot flash`` with a fake ``pio`` on PATH that records how it was called."""

from __future__ import annotations

import stat
from io import StringIO
from pathlib import Path

import pytest
from rich.console import Console

from floorbot.cli.flash import FlashError, find_repo_root, flash, pio_arguments
from floorbot.cli.main import main


def _fake_pio(folder: Path, exit_status: int = 0, output: str = "") -> Path:
    """A ``pio`` in ``folder`` that writes its arguments, one a line, then its working
    directory to ``folder/pio.log``, prints ``output`` and exits with ``exit_status``."""
    folder.mkdir(parents=True, exist_ok=True)
    log = folder / "pio.log"
    script = folder / "pio"
    script.write_text(
        "#!/bin/sh\n"
        f'for arg in "$@"; do printf "%s\\n" "$arg"; done > "{log}"\n'
        f'pwd >> "{log}"\n'
        f"printf '%s\\n' '{output}'\n"
        f"exit {exit_status}\n",
        encoding="utf-8",
    )
    script.chmod(script.stat().st_mode | stat.S_IXUSR)
    return log


def _only_on_path(monkeypatch: pytest.MonkeyPatch, folder: Path) -> None:
    monkeypatch.setenv("PATH", str(folder))
    monkeypatch.setattr("floorbot.cli.flash.VENV_BIN", folder)  # no venv's pio either


def test_flash_runs_pio_upload_from_the_repository_root(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    log = _fake_pio(tmp_path / "bin")
    _only_on_path(monkeypatch, tmp_path / "bin")
    assert main(["flash", "--port", "/dev/ttyACM7"]) == 0
    *argv, cwd = log.read_text(encoding="utf-8").splitlines()
    assert argv == ["run", "-e", "uno", "-t", "upload", "--upload-port", "/dev/ttyACM7"]
    assert (Path(cwd) / "platformio.ini").is_file()  # the checkout this floorbot runs from
    assert "$ pio run -e uno -t upload --upload-port /dev/ttyACM7" in capsys.readouterr().out


def test_flash_without_a_port_lets_platformio_find_the_uno(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = _fake_pio(tmp_path / "bin")
    _only_on_path(monkeypatch, tmp_path / "bin")
    assert main(["flash"]) == 0
    assert log.read_text(encoding="utf-8").splitlines()[:-1] == pio_arguments(None)[1:]


def test_flash_exits_with_platformios_status(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _fake_pio(tmp_path / "bin", exit_status=3)
    _only_on_path(monkeypatch, tmp_path / "bin")
    assert main(["flash", "--port", "/dev/ttyACM7"]) == 3
    assert "PlatformIO exited with status 3" in capsys.readouterr().out


def test_an_unreachable_registry_is_not_blamed_on_the_port(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _fake_pio(tmp_path / "bin", exit_status=1,
              output="HTTPClientError: Could not resolve host")  # fmt: skip
    _only_on_path(monkeypatch, tmp_path / "bin")
    assert main(["flash", "--port", "/dev/ttyACM7"]) == 1
    out = capsys.readouterr().out
    assert "HTTPClientError" in out  # PlatformIO's own output still shows
    assert "could not download" in out and "tools/pio-offline" in out
    assert "serial monitor" not in out


def test_an_upload_that_cannot_reach_the_uno_names_the_port(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _fake_pio(tmp_path / "bin", exit_status=1,
              output="avrdude: ser_open(): cannot open device /dev/ttyACM7")  # fmt: skip
    _only_on_path(monkeypatch, tmp_path / "bin")
    assert main(["flash", "--port", "/dev/ttyACM7"]) == 1
    out = capsys.readouterr().out
    assert "could not reach the Uno" in out and "/dev/ttyACM7" in out


def test_the_venvs_own_pio_is_found_without_an_activated_venv(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    log = _fake_pio(tmp_path / "venv-bin")
    monkeypatch.setenv("PATH", str(tmp_path))  # no pio on PATH
    monkeypatch.setattr("floorbot.cli.flash.VENV_BIN", tmp_path / "venv-bin")
    assert main(["flash"]) == 0
    assert log.read_text(encoding="utf-8").splitlines()[:-1] == pio_arguments(None)[1:]


def test_without_pio_it_says_what_to_install_and_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _only_on_path(monkeypatch, tmp_path)  # an empty folder: no pio anywhere
    assert main(["flash", "--port", "/dev/ttyACM7"]) == 2
    err = capsys.readouterr().err
    assert "`pio` is not on PATH" in err
    assert "`pip install platformio`" in err
    assert "pio run -e uno -t upload --upload-port /dev/ttyACM7" in err
    assert "Traceback" not in err


def test_the_root_is_the_nearest_folder_with_platformio_ini(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    repo = tmp_path / "clone"
    package = repo / "companion" / "floorbot" / "cli"
    package.mkdir(parents=True)
    (repo / "platformio.ini").write_text("[env:uno]\n", encoding="utf-8")
    assert find_repo_root(package) == repo
    log = _fake_pio(tmp_path / "bin")
    _only_on_path(monkeypatch, tmp_path / "bin")
    assert flash(None, Console(file=StringIO()), start=package) == 0
    assert log.read_text(encoding="utf-8").splitlines()[-1] == str(repo)


def test_a_pip_installed_copy_is_told_to_clone_the_repository(tmp_path: Path) -> None:
    site_packages = tmp_path / "lib" / "site-packages" / "floorbot" / "cli"
    site_packages.mkdir(parents=True)
    with pytest.raises(FlashError, match=r"no platformio\.ini in .* or any folder above it") as e:
        find_repo_root(site_packages)
    assert "git clone" in str(e.value)
