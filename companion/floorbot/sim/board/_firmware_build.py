"""cffi recipe for ``floorbot.sim.board._firmware``: the firmware core (firmware/lib/) and its
host board (firmware/host/fb_host.cpp), compiled as a Python extension at install time.

Run by setup.py (``cffi_modules``); paths are relative to the repository root, where
setuptools runs the build.
"""

from __future__ import annotations

from pathlib import Path

from cffi import FFI

ROOT = Path(__file__).resolve().parents[4]
HEADER = ROOT / "firmware" / "host" / "fb_host.h"


def _declarations(header: Path) -> str:
    """The C declarations of a header, without preprocessor lines and extern "C" guards
    (cffi's cdef takes plain declarations)."""
    keep = []
    for line in header.read_text().splitlines():
        stripped = line.strip()
        if stripped.startswith("#") or stripped in ('extern "C" {', "}"):
            continue
        keep.append(line)
    return "\n".join(keep)


def _relative(path: Path) -> str:
    return str(path.relative_to(ROOT))


lib_dirs = sorted(p for p in (ROOT / "firmware" / "lib").iterdir() if p.is_dir())
sources = [ROOT / "firmware" / "host" / "fb_host.cpp"]
sources += sorted(p for d in lib_dirs for p in d.glob("*.cpp"))

ffibuilder = FFI()
ffibuilder.cdef(_declarations(HEADER))
ffibuilder.set_source(
    "floorbot.sim.board._firmware",
    '#include "fb_host.h"',
    sources=[_relative(p) for p in sources],
    include_dirs=[
        _relative(p) for p in [ROOT / "firmware" / "host", ROOT / "firmware" / "include", *lib_dirs]
    ],
    source_extension=".cpp",
    extra_compile_args=["-std=c++17", "-O2", "-Wall", "-Wextra"],
)

if __name__ == "__main__":
    ffibuilder.compile(verbose=True)
