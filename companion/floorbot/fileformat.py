"""Validated reading and atomic writing of the YAML files a user edits.

Every loader in floorbot reads its file through :class:`Fields`, so every mistake is
reported the same way: a :class:`~floorbot.errors.FileFormatError` naming the file, the
dotted key ("furniture[2].size") and what was expected. Unknown keys are errors too, so a
typo never silently falls back to a default.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Final

import yaml

from floorbot.errors import FileFormatError


class _Missing:
    """Marker for "no default: the key is required"."""

    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Final = _Missing()


def _is_number(value: object) -> bool:
    # YAML's true/false are Python bools, which are ints: never accept them as numbers.
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _describe_range(lo: float | None, hi: float | None, lo_open: bool) -> str:
    if lo is not None and hi is not None:
        return f"in {lo:g}..{hi:g}"
    if lo is not None:
        return f"{'>' if lo_open else '>='} {lo:g}"
    if hi is not None:
        return f"<= {hi:g}"
    return ""


def load_yaml_document(path: str | Path) -> object:
    """Parse one YAML file; any I/O or syntax problem becomes a FileFormatError."""
    file_path = Path(path)
    try:
        text = file_path.read_text(encoding="utf-8")
    except OSError as err:
        raise FileFormatError(file_path, "", "a readable file", err.strerror) from err
    except UnicodeDecodeError as err:
        raise FileFormatError(file_path, "", "UTF-8 text", str(err)) from err
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as err:
        raise FileFormatError(file_path, "", "valid YAML", str(err).replace("\n", " ")) from err


def open_document(path: str | Path, expected_format: str) -> Fields:
    """Read a YAML mapping whose ``format`` key must equal ``expected_format``.

    Returns the top-level :class:`Fields` with ``format`` already consumed.
    """
    file_path = Path(path)
    data = load_yaml_document(file_path)
    if not isinstance(data, Mapping):
        raise FileFormatError(file_path, "", "a YAML mapping at the top level", type(data).__name__)
    fields = Fields(file_path, "", data)
    found = fields.str_("format")
    if found != expected_format:
        raise FileFormatError(file_path, "format", repr(expected_format), found)
    return fields


def write_text_atomic(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` so a reader sees the old file or the new one, never half.

    The text goes to a temporary file in the same folder, is flushed to disk, and then
    replaces the target with one rename (atomic on POSIX and on Windows for one volume).
    """
    write_bytes_atomic(path, text.encode("utf-8"))


def write_bytes_atomic(path: str | Path, data: bytes, *, sync: bool = True) -> None:
    """:func:`write_text_atomic` for bytes (an encoded image).

    ``sync=False`` skips forcing the data to the disk before the rename: the file still
    replaces the old one whole, and survives the process being killed (the page cache
    keeps it), though not a power cut; for files rewritten many times a second (a
    session's saved state), where a sync would cost more than the work it records.
    """
    target = Path(path)
    fd, temp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            if sync:
                os.fsync(handle.fileno())
        os.replace(temp_name, target)
    except BaseException:
        Path(temp_name).unlink(missing_ok=True)
        raise


def dump_yaml(data: object) -> str:
    """YAML text for a plain data tree, keys in the given order, short lists inline."""
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=100)


class Fields:
    """One mapping of a document, with the dotted key that leads to it.

    Each accessor consumes a key; :meth:`finish` then rejects any key nobody asked for.
    """

    def __init__(self, path: Path, prefix: str, data: Mapping[object, object]) -> None:
        self.path = path
        self.prefix = prefix
        self._data = data
        self._used: set[str] = set()

    # -- plumbing -----------------------------------------------------------------------
    def key(self, name: str) -> str:
        """Dotted key of ``name`` inside this mapping ("walls[0].thickness_m")."""
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, expected: str, found: object = None) -> FileFormatError:
        """The error for key ``name`` (use "" for this mapping itself)."""
        return FileFormatError(self.path, self.key(name) if name else self.prefix, expected, found)

    def has(self, name: str) -> bool:
        """True when the key is present (and not null)."""
        return self._data.get(name) is not None

    def _take(self, name: str, default: object, expected: str) -> object:
        self._used.add(name)
        value = self._data.get(name)
        if value is None:
            if isinstance(default, _Missing):
                raise self.error(name, f"{expected} (the key is missing)")
            return default
        return value

    def _absent(self, name: str) -> bool:
        """True (and the key consumed) when the key is absent.

        Accessors then return their default as it is, never validated against the range.
        """
        if self.has(name):
            return False
        self._used.add(name)
        return True

    def finish(self) -> None:
        """Raise on the first key that no accessor consumed."""
        for name in self._data:
            if name not in self._used:
                known = ", ".join(sorted(self._used)) or "no keys"
                raise self.error(str(name), f"a known key (one of: {known})")

    # -- scalars ------------------------------------------------------------------------
    def float_(
        self,
        name: str,
        default: float | _Missing = REQUIRED,
        *,
        lo: float | None = None,
        hi: float | None = None,
        lo_open: bool = False,
    ) -> float:
        """A finite number, optionally within [lo, hi] (or (lo, hi] with ``lo_open``)."""
        if not isinstance(default, _Missing) and self._absent(name):
            return float(default)
        expected = " ".join(("a number", _describe_range(lo, hi, lo_open))).strip()
        value = self._take(name, default, expected)
        if not _is_number(value) or not math.isfinite(float(value)):  # type: ignore[arg-type]
            raise self.error(name, expected, value)
        number = float(value)  # type: ignore[arg-type]
        too_low = lo is not None and (number <= lo if lo_open else number < lo)
        if too_low or (hi is not None and number > hi):
            raise self.error(name, expected, value)
        return number

    def int_(
        self,
        name: str,
        default: int | _Missing = REQUIRED,
        *,
        lo: int | None = None,
        hi: int | None = None,
    ) -> int:
        """An integer, optionally within [lo, hi]."""
        if not isinstance(default, _Missing) and self._absent(name):
            return default
        expected = " ".join(("an integer", _describe_range(lo, hi, False))).strip()
        value = self._take(name, default, expected)
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(name, expected, value)
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            raise self.error(name, expected, value)
        return value

    def str_(
        self,
        name: str,
        default: str | _Missing = REQUIRED,
        *,
        choices: Sequence[str] | None = None,
    ) -> str:
        """A non-empty string, optionally one of ``choices``."""
        if not isinstance(default, _Missing) and self._absent(name):
            return default
        expected = f"one of {', '.join(choices)}" if choices else "a non-empty string"
        value = self._take(name, default, expected)
        if not isinstance(value, str) or not value or (choices and value not in choices):
            raise self.error(name, expected, value)
        return value

    def bool_(self, name: str, default: bool | _Missing = REQUIRED) -> bool:
        """true or false."""
        if not isinstance(default, _Missing) and self._absent(name):
            return default
        value = self._take(name, default, "true or false")
        if not isinstance(value, bool):
            raise self.error(name, "true or false", value)
        return value

    # -- sequences ----------------------------------------------------------------------
    def vector(
        self, name: str, size: int, default: tuple[float, ...] | _Missing = REQUIRED
    ) -> tuple[float, ...]:
        """A list of exactly ``size`` finite numbers."""
        if not isinstance(default, _Missing) and self._absent(name):
            return default
        expected = f"a list of {size} numbers"
        value = self._take(name, default, expected)
        return self._vector_value(name, value, size, expected)

    def _vector_value(
        self, name: str, value: object, size: int, expected: str
    ) -> tuple[float, ...]:
        if not isinstance(value, (list, tuple)) or len(value) != size:
            raise self.error(name, expected, value)
        if not all(_is_number(v) and math.isfinite(float(v)) for v in value):
            raise self.error(name, expected, value)
        return tuple(float(v) for v in value)

    def positive_vector(self, name: str, size: int) -> tuple[float, ...]:
        """A required list of ``size`` numbers, each > 0."""
        expected = f"a list of {size} numbers > 0"
        value = self._take(name, REQUIRED, expected)
        vector = self._vector_value(name, value, size, expected)
        if min(vector) <= 0.0:
            raise self.error(name, expected, value)
        return vector

    def points(self, name: str, min_count: int) -> tuple[tuple[float, float], ...]:
        """A list of at least ``min_count`` [x, y] points."""
        expected = f"a list of at least {min_count} [x, y] points"
        value = self._take(name, REQUIRED, expected)
        if not isinstance(value, (list, tuple)) or len(value) < min_count:
            raise self.error(name, expected, value)
        result = []
        for index, item in enumerate(value):
            x, y = self._vector_value(f"{name}[{index}]", item, 2, "an [x, y] point [m]")
            result.append((x, y))
        return tuple(result)

    def colour(self, name: str, default: tuple[int, int, int]) -> tuple[int, int, int]:
        """An [r, g, b] colour, each an integer 0..255."""
        if not isinstance(default, _Missing) and self._absent(name):
            return default
        expected = "an [r, g, b] colour of integers 0..255"
        value = self._take(name, default, expected)
        if (
            not isinstance(value, (list, tuple))
            or len(value) != 3
            or not all(
                isinstance(v, int) and not isinstance(v, bool) and 0 <= v <= 255 for v in value
            )
        ):
            raise self.error(name, expected, value)
        return (int(value[0]), int(value[1]), int(value[2]))

    # -- nesting ------------------------------------------------------------------------
    def mapping(self, name: str, *, required: bool = False) -> Fields:
        """The nested mapping under ``name`` (an empty one when absent and optional)."""
        value = self._take(name, REQUIRED if required else {}, "a mapping")
        if not isinstance(value, Mapping):
            raise self.error(name, "a mapping", value)
        return Fields(self.path, self.key(name), value)

    def mappings(self, name: str) -> list[Fields]:
        """The list of mappings under ``name`` (empty when absent)."""
        value = self._take(name, [], "a list of mappings")
        if not isinstance(value, list):
            raise self.error(name, "a list of mappings", value)
        result = []
        for index, item in enumerate(value):
            item_key = f"{name}[{index}]"
            if not isinstance(item, Mapping):
                raise self.error(item_key, "a mapping", item)
            result.append(Fields(self.path, self.key(item_key), item))
        return result
