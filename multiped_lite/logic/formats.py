"""Versioned, non-pickle file formats of the logic package (npz + JSON header, JSON)."""

from __future__ import annotations

import json
import os
import zipfile
import zlib
from typing import Any

import numpy as np

__all__ = ["FormatError", "write_npz", "read_npz", "write_json", "read_json"]


class FormatError(ValueError):
    """A file is not a (readable, supported) multiped-lite logic file."""


def write_npz(path: str | os.PathLike, kind: str, version: int, header: dict, arrays: dict) -> None:
    """Write ``arrays`` and a JSON ``header`` (stored as uint8 bytes) to an ``.npz`` file."""
    head = dict(header, format=kind, version=version)
    blob = np.frombuffer(json.dumps(head, sort_keys=True).encode("utf-8"), dtype=np.uint8)
    with open(path, "wb") as f:
        np.savez_compressed(f, __header__=blob, **arrays)


def read_npz(
    path: str | os.PathLike, kind: str, version: int, required: tuple[str, ...]
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """Read a file written by :func:`write_npz`; raise :class:`FormatError` on any problem."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as exc:
        raise FormatError(f"{path}: not a readable {kind} file ({exc})") from exc
    if "__header__" not in arrays:
        raise FormatError(f"{path}: no header; not a {kind} file")
    try:
        head = json.loads(arrays.pop("__header__").tobytes().decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FormatError(f"{path}: corrupt header ({exc})") from exc
    _check_head(path, head, kind, version)
    missing = [k for k in required if k not in arrays]
    if missing:
        raise FormatError(f"{path}: corrupt {kind} file, missing arrays {missing}")
    return head, arrays


def write_json(path: str | os.PathLike, kind: str, version: int, payload: dict) -> None:
    """Write a JSON document with ``format``/``version`` fields."""
    doc = {"format": kind, "version": version, **payload}
    with open(path, "w", encoding="utf-8") as f:
        json.dump(doc, f, indent=1, allow_nan=False)
        f.write("\n")


def read_json(path: str | os.PathLike, kind: str, version: int) -> dict[str, Any]:
    """Read a JSON document written by :func:`write_json`; :class:`FormatError` on problems."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except FileNotFoundError:
        raise
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise FormatError(f"{path}: not a readable {kind} file ({exc})") from exc
    _check_head(path, doc, kind, version)
    return doc


def _check_head(path, head: Any, kind: str, version: int) -> None:
    if not isinstance(head, dict) or head.get("format") != kind:
        got = head.get("format") if isinstance(head, dict) else type(head).__name__
        raise FormatError(f"{path}: expected a {kind!r} file, found format {got!r}")
    if head.get("version") != version:
        raise FormatError(
            f"{path}: {kind} file version {head.get('version')!r} is not supported "
            f"(this version of multiped-lite reads version {version})"
        )
