"""Versioned, non-pickle file formats of the logic package (npz + JSON header, JSON).

Writers go through :func:`multiped_lite.files.atomic_write` (a file is the old one or the
whole new one). Readers check everything before they allocate: every array's declared
shape and dtype against the bytes stored for it (:func:`npz_shapes`), JSON without
``NaN``/``Infinity`` and without deep nesting (:func:`parse_json`); any problem is a
:class:`FormatError` naming the file and what is wrong.
"""

from __future__ import annotations

import json
import math
import os
import struct
import zipfile
import zlib
from typing import Any

import numpy as np

from multiped_lite.files import atomic_write

__all__ = [
    "FormatError",
    "write_npz",
    "read_npz",
    "write_json",
    "read_json",
    "parse_json",
    "npz_shapes",
    "npz_load",
    "MAX_CODES",
]

MAX_CODES = 2**15
"""Neurons, output levels, inputs and input values are stored as int16: at most this many."""

# what a broken zip or npy member raises inside zipfile / zlib / numpy's npy reader
_NPZ_ERRORS = (
    OSError,
    ValueError,
    EOFError,
    KeyError,
    zipfile.BadZipFile,
    zlib.error,
    struct.error,
    NotImplementedError,
    RuntimeError,
)
_DEFLATE_RATIO = 1032  # deflate never expands more than this (a member claiming more lies)


class FormatError(ValueError):
    """A file is not a (readable, supported) multiped-lite logic file."""


def write_npz(path: str | os.PathLike, kind: str, version: int, header: dict, arrays: dict) -> None:
    """Write ``arrays`` and a JSON ``header`` (stored as uint8 bytes) to an ``.npz`` file."""
    head = dict(header, format=kind, version=version)
    text = json.dumps(head, sort_keys=True, allow_nan=False)
    blob = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    with atomic_write(path, "wb") as f:
        np.savez_compressed(f, __header__=blob, **arrays)


def read_npz(
    path: str | os.PathLike,
    kind: str,
    version: int,
    required: tuple[str, ...],
    check=None,
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read a file written by :func:`write_npz`; raise :class:`FormatError` on any problem.

    ``check(head, shapes)`` (shapes: name -> (shape, dtype)) runs before any array but the
    header is loaded, so that a header announcing more than the file holds allocates nothing.
    """
    shapes = npz_shapes(path, kind)
    if "__header__" not in shapes:
        raise FormatError(f"{path}: no header; not a {kind} file")
    shape, dtype = shapes.pop("__header__")
    if dtype != np.uint8 or len(shape) != 1:
        raise FormatError(f"{path}: corrupt header (dtype {dtype}, shape {shape})")
    blob = npz_load(path, kind, {"__header__": (shape, dtype)})["__header__"]
    try:
        text = blob.tobytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{path}: corrupt header ({exc})") from None
    head = parse_json(text, f"{path}: corrupt {kind} header")
    _check_head(path, head, kind, version)
    missing = [k for k in required if k not in shapes]
    if missing:
        raise FormatError(f"{path}: corrupt {kind} file, missing arrays {missing}")
    if check is not None:
        check(head, shapes)
    return head, npz_load(path, kind, shapes)


def write_json(path: str | os.PathLike, kind: str, version: int, payload: dict) -> None:
    """Write a JSON document with ``format``/``version`` fields."""
    doc = {"format": kind, "version": version, **payload}
    text = json.dumps(doc, indent=1, allow_nan=False) + "\n"
    with atomic_write(path, "w") as f:
        f.write(text)


def read_json(path: str | os.PathLike, kind: str, version: int) -> dict[str, Any]:
    """Read a JSON document written by :func:`write_json`; :class:`FormatError` on problems."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError) as exc:
        raise FormatError(f"{path}: not a readable {kind} file ({exc})") from None
    doc = parse_json(text, f"{path}: not a readable {kind} file")
    _check_head(path, doc, kind, version)
    return doc


def _refuse_constant(name: str):
    raise ValueError(f"{name} is not a finite number")


def _finite_float(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(f"{text} is not a finite number")
    return value


def parse_json(text: str, what: str) -> Any:
    """JSON without NaN/Infinity; :class:`FormatError` ``"{what} (...)"`` if it is not.

    >>> parse_json('{"r": NaN}', "x.json")
    Traceback (most recent call last):
    ...
    multiped_lite.logic.formats.FormatError: x.json (NaN is not a finite number)
    """
    try:
        return json.loads(text, parse_constant=_refuse_constant, parse_float=_finite_float)
    except RecursionError:
        raise FormatError(f"{what} (JSON nested too deeply)") from None
    except ValueError as exc:  # JSONDecodeError, NaN/Infinity, ints of over 4300 digits
        raise FormatError(f"{what} ({exc})") from None


def npz_shapes(path: str | os.PathLike, what: str) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Shape and dtype of every array of an ``.npz``, read from its headers (no array is
    loaded); a member whose declared size is not what the file stores is refused."""
    size = os.path.getsize(path)  # (FileNotFoundError passes)
    try:
        with zipfile.ZipFile(path) as zf:
            out = {}
            for info in zf.infolist():
                if not info.filename.endswith(".npy"):
                    continue
                _check_stored(info, size)
                with zf.open(info) as f:
                    shape, dtype, _, offset = _npy_header(f)
                if offset + math.prod(shape) * dtype.itemsize != info.file_size:
                    raise ValueError(f"array {info.filename[:-4]!r} {shape} is not what is stored")
                out[info.filename[:-4]] = (shape, dtype)
            return out
    except _NPZ_ERRORS as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise FormatError(f"{path}: not a readable {what} file ({exc})") from None


def npz_load(
    path: str | os.PathLike, what: str, shapes: dict[str, tuple[tuple[int, ...], np.dtype]]
) -> dict[str, np.ndarray]:
    """The arrays ``shapes`` (from :func:`npz_shapes`, checked by the caller) of an ``.npz``;
    each is allocated only after its header is found to be as expected."""
    try:
        with zipfile.ZipFile(path) as zf:
            out = {}
            for name, (shape, dtype) in shapes.items():
                with zf.open(name + ".npy") as f:
                    got_shape, got_dtype, fortran, _ = _npy_header(f)
                    if (got_shape, got_dtype) != (shape, dtype):
                        raise ValueError(f"array {name!r} changed while reading")
                    out[name] = _read_data(f, shape, dtype, fortran)
            return out
    except _NPZ_ERRORS as exc:
        if isinstance(exc, FileNotFoundError):
            raise
        raise FormatError(f"{path}: not a readable {what} file ({exc})") from None


def _check_stored(info: zipfile.ZipInfo, file_size: int) -> None:
    """A member's sizes must be possible in a file of `file_size` bytes."""
    if info.header_offset + info.compress_size > file_size:
        raise ValueError(f"member {info.filename!r} runs past the end of the file")
    if info.compress_type == zipfile.ZIP_STORED:
        ok = info.file_size == info.compress_size
    else:
        ok = info.file_size <= _DEFLATE_RATIO * info.compress_size + 1024
    if not ok:
        raise ValueError(f"member {info.filename!r} claims {info.file_size} bytes")


def _npy_header(f) -> tuple[tuple[int, ...], np.dtype, bool, int]:
    """(shape, dtype, Fortran order, data offset) of an npy member."""
    version = np.lib.format.read_magic(f)
    if version == (1, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_1_0(f)
    elif version == (2, 0):
        shape, fortran, dtype = np.lib.format.read_array_header_2_0(f)
    else:
        raise ValueError(f"npy version {version} is not supported")
    if dtype.hasobject:
        raise ValueError("an object array (pickle) is never loaded")
    return tuple(int(s) for s in shape), dtype, bool(fortran), f.tell()


def _read_data(f, shape: tuple[int, ...], dtype: np.dtype, fortran: bool) -> np.ndarray:
    flat = np.empty(math.prod(shape), dtype)
    buf = memoryview(flat.view(np.uint8))
    pos = 0
    while pos < len(buf):
        got = f.readinto(buf[pos:])
        if not got:
            raise EOFError("array data ends early")
        pos += got
    if f.read(1):  # (reading to the end also checks the member's CRC)
        raise ValueError("array data is longer than its header says")
    return flat.reshape(shape, order="F" if fortran else "C")


def _check_head(path, head: Any, kind: str, version: int) -> None:
    if not isinstance(head, dict) or head.get("format") != kind:
        got = head.get("format") if isinstance(head, dict) else type(head).__name__
        raise FormatError(f"{path}: expected a {kind!r} file, found format {got!r}")
    if head.get("version") != version or isinstance(head.get("version"), bool):
        raise FormatError(
            f"{path}: {kind} file version {head.get('version')!r} is not supported "
            f"(this version of multiped-lite reads version {version})"
        )
