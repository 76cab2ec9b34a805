"""The session's state on disk, for ``floorbot clean --resume RUNDIR``.

What a session needs to go on where it was is held by its parts, each as a small typed
dataclass (:class:`floorbot.mapping.grid.GridState`, the localizer's, the coverage
strategy's, the simulator's truth): ``part.state()`` returns one, ``part.restore(state)``
puts it back. This module stores such dataclasses and reads them back, typed, in two
files of the run folder's ``state/``:

* ``state.json``: every part's small state (poses, filter, counters, the strategy's
  bookkeeping) and the session time it was taken at; written every
  ``STATE_PERIOD_S`` of session time.
* ``maps.npz``: the large arrays (the robot's grid and its layers; in simulation the
  true coverage mask), with the time they were taken at; every ``MAPS_PERIOD_S``.

A killed session thus loses at most ``MAPS_PERIOD_S`` of mapping and cleaning progress and
``STATE_PERIOD_S`` of pose. Both files are replaced atomically (a temporary file renamed
over the old one), so a reader finds the old or the new file, never half of one; they are
not forced to the disk (no fsync): they must survive the process being killed, which the
page cache does, not a power cut, which the robot's own watchdog handles.

Encoding (:func:`encode`, :func:`decode`): a dataclass becomes a JSON object of its fields;
tuples and lists become lists; a numpy array becomes ``{"npz": KEY}`` in the large file or
``{"array": [...], "dtype": ...}`` inline. Decoding follows the dataclass's type hints, so
what comes back is the same dataclass; a file that does not fit names the key.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import types
import typing
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from floorbot.errors import FileFormatError
from floorbot.fileformat import write_bytes_atomic

STATE_FORMAT = "floorbot-session-state/1"
STATE_PERIOD_S = 0.5  # [s] of session time between saves of the small state
MAPS_PERIOD_S = 2.0  # [s] of session time between saves of the large arrays
STATE_FILE = "state.json"
MAPS_FILE = "maps.npz"

T = TypeVar("T")


def encode(value: object, arrays: dict[str, np.ndarray[Any, Any]] | None, key: str = "") -> object:
    """``value`` as JSON data; numpy arrays go into ``arrays`` under their dotted key (or
    inline when ``arrays`` is None)."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {
            f.name: encode(getattr(value, f.name), arrays, f"{key}.{f.name}".lstrip("."))
            for f in dataclasses.fields(value)
        }
    if isinstance(value, np.ndarray):
        if arrays is None:
            return {"array": value.tolist(), "dtype": str(value.dtype)}
        arrays[key] = value
        return {"npz": key}
    if isinstance(value, dict):
        return {str(k): encode(v, arrays, f"{key}.{k}") for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [encode(v, arrays, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        return {"float": repr(value)}  # JSON has no inf / nan
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, bool | int | float | str):
        return value
    raise TypeError(f"{key}: cannot store a {type(value).__name__} in the session state")


def decode(
    kind: type[T], data: object, arrays: dict[str, np.ndarray[Any, Any]], where: str, key: str = ""
) -> T:
    """The ``kind`` dataclass (or value) that :func:`encode` wrote as ``data``.

    Raises:
        FileFormatError: ``data`` does not fit ``kind`` (naming ``where`` and the key).
    """
    return typing.cast(T, _decode(kind, data, arrays, where, key))


def _decode(kind: Any, data: object, arrays: dict[str, Any], where: str, key: str) -> object:
    def bad(expected: str) -> FileFormatError:
        return FileFormatError(where, key, expected, data)

    origin = typing.get_origin(kind)
    args = typing.get_args(kind)
    if dataclasses.is_dataclass(kind) and isinstance(kind, type):
        if not isinstance(data, dict):
            raise bad(f"an object of {kind.__name__}'s fields")
        hints = typing.get_type_hints(kind)
        values = {}
        for f in dataclasses.fields(kind):
            sub = f"{key}.{f.name}".lstrip(".")
            if f.name not in data:
                raise FileFormatError(where, sub, "a value (the state of another version?)")
            values[f.name] = _decode(hints[f.name], data[f.name], arrays, where, sub)
        return kind(**values)
    if isinstance(kind, type) and issubclass(kind, tuple) and hasattr(kind, "_fields"):
        hints = typing.get_type_hints(kind)  # a NamedTuple (Pose2D)
        if not isinstance(data, list) or len(data) != len(kind._fields):
            raise bad(f"a list of {len(kind._fields)} values ({', '.join(kind._fields)})")
        fields: tuple[str, ...] = kind._fields
        items = [_decode(hints[n], v, arrays, where, f"{key}.{n}")
                 for n, v in zip(fields, data, strict=True)]  # fmt: skip
        named: Any = kind
        return named(*items)
    if origin in (typing.Union, types.UnionType):
        if data is None and type(None) in args:
            return None
        others = [a for a in args if a is not type(None)]
        if len(others) == 1:
            return _decode(others[0], data, arrays, where, key)
        raise bad("a value of a single type (a union of types cannot be read back)")
    if origin is typing.Literal:
        if data not in args:
            raise bad(f"one of {args}")
        return data
    if kind is np.ndarray or origin is np.ndarray:
        return _array(data, arrays, bad)
    if origin in (tuple, list):
        if not isinstance(data, list):
            raise bad("a list")
        if origin is tuple and not (len(args) == 2 and args[1] is Ellipsis):
            if len(args) != len(data):
                raise bad(f"a list of {len(args)} values")
            return tuple(
                _decode(a, v, arrays, where, f"{key}[{i}]")
                for i, (a, v) in enumerate(zip(args, data, strict=True))
            )
        item = args[0] if args else Any
        items = [_decode(item, v, arrays, where, f"{key}[{i}]") for i, v in enumerate(data)]
        return tuple(items) if origin is tuple else items
    if origin is dict:
        if not isinstance(data, dict):
            raise bad("an object")
        return {k: _decode(args[1], v, arrays, where, f"{key}.{k}") for k, v in data.items()}
    if kind is float:
        if isinstance(data, dict) and set(data) == {"float"}:
            return float(data["float"])
        if isinstance(data, bool) or not isinstance(data, int | float):
            raise bad("a number")
        return float(data)
    if kind is int:
        if isinstance(data, bool) or not isinstance(data, int):
            raise bad("an integer")
        return data
    if kind in (str, bool):
        if not isinstance(data, kind):
            raise bad(f"a {kind.__name__}")
        return data
    if kind is Any:
        return data
    raise TypeError(f"{key}: the session state cannot hold a {kind}")


def _array(data: object, arrays: dict[str, Any], bad: Any) -> np.ndarray[Any, Any]:
    if isinstance(data, dict) and "npz" in data:
        stored = arrays.get(str(data["npz"]))
        if stored is None:
            raise bad("an array of the maps file")
        return np.asarray(stored)
    if isinstance(data, dict) and "array" in data and "dtype" in data:
        return np.asarray(data["array"], dtype=np.dtype(str(data["dtype"])))
    raise bad("an array")


@dataclasses.dataclass(frozen=True)
class SavedState:
    """What ``state/`` held: the session time [s] of the small state and of the maps, and
    each part's encoded data (decode them with :func:`decode` and the part's type)."""

    elapsed_s: float
    maps_elapsed_s: float
    parts: dict[str, object]
    maps: dict[str, object]
    arrays: dict[str, np.ndarray[Any, Any]]
    folder: Path

    def part(self, name: str, kind: type[T]) -> T:
        """The small state of the part ``name`` as a ``kind``."""
        if name not in self.parts:
            raise FileFormatError(self.folder / STATE_FILE, f"parts.{name}", "the part's state")
        return decode(kind, self.parts[name], self.arrays, str(self.folder / STATE_FILE), name)

    def map_part(self, name: str, kind: type[T]) -> T:
        """The large state of the part ``name`` as a ``kind``."""
        if name not in self.maps:
            raise FileFormatError(self.folder / MAPS_FILE, name, "the part's arrays")
        return decode(kind, self.maps[name], self.arrays, str(self.folder / MAPS_FILE), name)

    def has_part(self, name: str) -> bool:
        """True if the small state holds the part ``name``."""
        return name in self.parts

    def has_map_part(self, name: str) -> bool:
        """True if the maps hold the part ``name``."""
        return name in self.maps


def encode_state(elapsed_s: float, parts: dict[str, object]) -> bytes:
    """The bytes of ``state.json`` for the small parts (dataclasses), at session time [s]."""
    document = {
        "format": STATE_FORMAT,
        "elapsed_s": elapsed_s,
        "parts": {name: encode(part, None, name) for name, part in parts.items()},
    }
    return json.dumps(document).encode()


def write_state(folder: Path, elapsed_s: float, parts: dict[str, object]) -> None:
    """``state/state.json`` now (:func:`encode_state`)."""
    folder.mkdir(parents=True, exist_ok=True)
    write_bytes_atomic(folder / STATE_FILE, encode_state(elapsed_s, parts), sync=False)


def encode_maps(elapsed_s: float, parts: dict[str, object]) -> bytes:
    """The bytes of ``maps.npz`` for the large parts (dataclasses holding arrays), at
    session time [s]; cheap enough for the session's thread (the write can go elsewhere)."""
    arrays: dict[str, np.ndarray[Any, Any]] = {}
    index = {name: encode(part, arrays, name) for name, part in parts.items()}
    header = json.dumps({"format": STATE_FORMAT, "elapsed_s": elapsed_s, "parts": index})
    buffer = io.BytesIO()
    arrays["__index__"] = np.frombuffer(header.encode(), dtype=np.uint8)
    savez: Any = np.savez  # numpy's stub types **kwds as its own flag's type
    savez(buffer, **arrays)
    return buffer.getvalue()


def read_state(folder: Path) -> SavedState:
    """``state/``'s two files.

    Raises:
        FileFormatError: a file is missing or does not fit (naming it and the key).
    """
    state_path, maps_path = folder / STATE_FILE, folder / MAPS_FILE
    for path in (state_path, maps_path):
        if not path.is_file():
            raise FileFormatError(path, "", "the saved session state (was the run recorded?)")
    try:
        document = json.loads(state_path.read_text())
    except (OSError, ValueError) as exc:
        raise FileFormatError(state_path, "", "a JSON document", str(exc)) from exc
    if not isinstance(document, dict) or document.get("format") != STATE_FORMAT:
        raise FileFormatError(state_path, "format", STATE_FORMAT)
    try:
        with np.load(maps_path, allow_pickle=False) as npz:
            arrays = {name: np.array(npz[name]) for name in npz.files}
    except (OSError, ValueError) as exc:
        raise FileFormatError(maps_path, "", "a numpy .npz archive", str(exc)) from exc
    header_bytes = arrays.pop("__index__", None)
    if header_bytes is None:
        raise FileFormatError(maps_path, "__index__", "the archive's index")
    header = json.loads(header_bytes.tobytes().decode())
    if header.get("format") != STATE_FORMAT:
        raise FileFormatError(maps_path, "format", STATE_FORMAT)
    parts, maps = document.get("parts"), header.get("parts")
    if not isinstance(parts, dict) or not isinstance(maps, dict):
        raise FileFormatError(state_path, "parts", "an object of the parts' states")
    return SavedState(
        elapsed_s=decode(float, document.get("elapsed_s"), {}, str(state_path), "elapsed_s"),
        maps_elapsed_s=decode(float, header.get("elapsed_s"), {}, str(maps_path), "elapsed_s"),
        parts=parts,
        maps=maps,
        arrays=arrays,
        folder=folder,
    )
