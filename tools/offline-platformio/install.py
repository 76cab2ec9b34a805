#!/usr/bin/env python3
"""Install floorbot's offline PlatformIO packages into a project-local PlatformIO core dir.

Where the PlatformIO registry is unreachable, `platform = native`, `platform = atmelavr`
and PlatformIO's own build tool (`tool-scons`) cannot be downloaded. This script puts
local stand-ins for the three into a core dir (default: <repo>/.platformio-offline):

    packages/tool-scons/   SCons from the PyPI scons package (PlatformIO 6.2 needs
                           tool-scons ~4.41101.0, i.e. SCons 4.11.1)
    platforms/native/      host builds with Debian's gcc/g++
    platforms/atmelavr/    Uno builds with Debian's gcc-avr, avr-libc, arduino-core-avr

It is idempotent: a fingerprint of the package sources is kept in the core dir, and when it
matches the script returns at once. It never contacts the PlatformIO registry; SCons comes
from this Python's site-packages, a cached wheel, or `pip download` (PyPI).

Usually run by tools/pio-offline, not by hand.
"""

from __future__ import annotations

import argparse
import fcntl
import hashlib
import importlib
import json
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO_ROOT = HERE.parents[1]
DEFAULT_CORE_DIR = REPO_ROOT / ".platformio-offline"

# Keep in step with constraints.txt: PlatformIO 6.2.0 requires tool-scons ~4.41101.0.
SCONS_VERSION = "4.11.1"
STAMP_NAME = "floorbot-offline.json"

# (what must exist, Debian package that provides it, what it is needed for)
DEBIAN_REQUIREMENTS: tuple[tuple[str, str, str], ...] = (
    ("cmd:gcc", "gcc", "native tests"),
    ("cmd:g++", "g++", "native tests"),
    ("/usr/include/doctest/doctest.h", "doctest-dev", "native tests"),
    ("cmd:avr-gcc", "gcc-avr", "Uno builds"),
    ("cmd:avr-g++", "gcc-avr", "Uno builds"),
    ("cmd:avr-size", "binutils-avr", "Uno builds"),
    ("cmd:avr-objcopy", "binutils-avr", "Uno builds"),
    ("/usr/lib/avr/include/avr/io.h", "avr-libc", "Uno builds"),
    (
        "/usr/share/arduino/hardware/arduino/avr/cores/arduino/Arduino.h",
        "arduino-core-avr",
        "Uno builds",
    ),
)

# Installed item -> (source folder in this directory, package type, PlatformIO spec owner).
# tool-scons must say owner "platformio": PlatformIO core looks it up as platformio/tool-scons
# and would otherwise go to the registry. The platforms carry no owner, so they match the
# plain `platform = native` / `platform = atmelavr` of platformio.ini by name.
ITEMS: dict[str, tuple[str, str, str | None]] = {
    "packages/tool-scons": ("tool-scons", "tool", "platformio"),
    "platforms/native": ("platform-native", "platform", None),
    "platforms/atmelavr": ("platform-atmelavr", "platform", None),
}


def log(message: str) -> None:
    print(f"offline-platformio: {message}", file=sys.stderr)


def check_debian_packages() -> None:
    """Exit with status 2 and the apt-get command line if a needed Debian package is missing."""
    missing: dict[str, list[str]] = {}
    purposes: dict[str, str] = {}
    for requirement, package, purpose in DEBIAN_REQUIREMENTS:
        if requirement.startswith("cmd:"):
            name = requirement[4:]
            present = shutil.which(name) is not None
            what = f"{name} (on PATH)"
        else:
            present = os.path.exists(requirement)
            what = requirement
        if not present:
            missing.setdefault(package, []).append(what)
            purposes[package] = purpose
    if missing:
        for package, absent in missing.items():
            log(f"missing Debian package {package} ({purposes[package]}): no {', '.join(absent)}")
        log("install with: apt-get install " + " ".join(sorted(missing)))
        sys.exit(2)


def sources_fingerprint() -> str:
    """Hash of everything that goes into the core dir, so a change re-installs."""
    digest = hashlib.sha256(f"scons {SCONS_VERSION}\n".encode())
    digest.update(Path(__file__).read_bytes())
    for folder, _type, _owner in ITEMS.values():
        for path in sorted((HERE / folder).rglob("*")):
            if path.is_file() and "__pycache__" not in path.parts:
                digest.update(str(path.relative_to(HERE)).encode() + b"\0")
                digest.update(path.read_bytes())
    return digest.hexdigest()


def is_up_to_date(core_dir: Path, fingerprint: str) -> bool:
    stamp = core_dir / STAMP_NAME
    if not stamp.is_file():
        return False
    try:
        recorded = json.loads(stamp.read_text()).get("fingerprint")
    except (OSError, ValueError):
        return False
    return recorded == fingerprint and all((core_dir / item / ".piopm").is_file() for item in ITEMS)


def scons_from_site_packages() -> Path | None:
    """The SCons package folder of this Python, if it is the version PlatformIO needs."""
    try:
        scons = importlib.import_module("SCons")
    except ImportError:
        return None
    if getattr(scons, "__version__", None) != SCONS_VERSION or scons.__file__ is None:
        return None
    return Path(scons.__file__).resolve().parent


def scons_from_wheel(download_dir: Path, work_dir: Path, wheel: Path | None) -> Path:
    """Extract SCons/ from the scons wheel (given, cached, or fetched from PyPI by pip)."""
    wheel_name = f"scons-{SCONS_VERSION}-py3-none-any.whl"
    if wheel is None:
        wheel = download_dir / wheel_name
        if not wheel.is_file():
            download_dir.mkdir(parents=True, exist_ok=True)
            log(f"fetching {wheel_name} with pip")
            command = [
                sys.executable,
                "-m",
                "pip",
                "download",
                "--quiet",
                "--no-deps",
                "--only-binary=:all:",
                "--dest",
                str(download_dir),
                f"scons=={SCONS_VERSION}",
            ]
            if subprocess.run(command, check=False).returncode != 0 or not wheel.is_file():
                log(
                    f"could not get {wheel_name}: install scons=={SCONS_VERSION} into this "
                    "Python (tools/bootstrap-python) or pass --scons-wheel"
                )
                sys.exit(3)
    with zipfile.ZipFile(wheel) as archive:
        members = [name for name in archive.namelist() if name.startswith("SCons/")]
        if not members:
            log(f"{wheel} holds no SCons/ package")
            sys.exit(3)
        archive.extractall(work_dir / "wheel", members)
    return work_dir / "wheel" / "SCons"


def write_piopm(folder: Path, pkg_type: str, owner: str | None) -> None:
    """Write the metadata PlatformIO keeps beside each installed package (.piopm)."""
    manifest_name = "package.json" if pkg_type == "tool" else "platform.json"
    manifest = json.loads((folder / manifest_name).read_text())
    metadata = {
        "type": pkg_type,
        "name": manifest["name"],
        "version": manifest["version"],
        "spec": {
            "owner": owner,
            "id": None,
            "name": manifest["name"],
            "requirements": None,
            "uri": None,
        },
    }
    (folder / ".piopm").write_text(json.dumps(metadata) + "\n")


def install(core_dir: Path, fingerprint: str, wheel: Path | None) -> None:
    core_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".install-", dir=core_dir) as tmp:
        work_dir = Path(tmp)
        staged: dict[str, Path] = {}
        for item, (folder, _pkg_type, _owner) in ITEMS.items():
            target = work_dir / item
            shutil.copytree(
                HERE / folder, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc")
            )
            staged[item] = target

        scons_src = None if wheel else scons_from_site_packages()
        if scons_src is None:
            scons_src = scons_from_wheel(core_dir / ".downloads", work_dir, wheel)
        shutil.copytree(
            scons_src,
            staged["packages/tool-scons"] / "SCons",
            ignore=shutil.ignore_patterns("__pycache__", "*.pyc"),
        )

        for item, (_folder, pkg_type, owner) in ITEMS.items():
            write_piopm(staged[item], pkg_type, owner)
            final = core_dir / item
            final.parent.mkdir(parents=True, exist_ok=True)
            # A package installed by other means under the same name would shadow ours.
            link = final.parent / f"{final.name}.pio-link"
            if link.exists():
                link.unlink()
            if final.exists():
                shutil.rmtree(final)
            staged[item].rename(final)

    stamp = {"fingerprint": fingerprint, "scons": SCONS_VERSION, "source": str(HERE)}
    (core_dir / STAMP_NAME).write_text(json.dumps(stamp, indent=2) + "\n")
    log(
        f"installed tool-scons (SCons {SCONS_VERSION}), platforms native and atmelavr "
        f"into {core_dir}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--core-dir",
        type=Path,
        default=DEFAULT_CORE_DIR,
        help=f"PlatformIO core dir to install into (default: {DEFAULT_CORE_DIR})",
    )
    parser.add_argument("--force", action="store_true", help="re-install even if up to date")
    parser.add_argument(
        "--scons-wheel",
        type=Path,
        help=f"use this scons-{SCONS_VERSION} wheel instead of looking for one",
    )
    args = parser.parse_args(argv)

    check_debian_packages()
    core_dir = args.core_dir.resolve()
    fingerprint = sources_fingerprint()
    if not args.force and not args.scons_wheel and is_up_to_date(core_dir, fingerprint):
        return 0
    core_dir.mkdir(parents=True, exist_ok=True)
    # Two commands started at once (e.g. parallel CI steps) install one after the other.
    with open(core_dir / ".install.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if args.force or args.scons_wheel or not is_up_to_date(core_dir, fingerprint):
            install(core_dir, fingerprint, args.scons_wheel)
    return 0


if __name__ == "__main__":
    sys.exit(main())
