"""Atomic file writing: a file is either the old one or the whole new one, never half.

Every writer of the kit goes through :func:`atomic_write`: it writes a temporary file in the
same folder, flushes it to disk (fsync), then renames it over the target. A process killed
mid-write leaves only its temporary (``.NAME.PID.tmp``), which the next write of the same
target removes once that process is gone. A target that is a symbolic link is written
through: the file the link points to is replaced, the link stays a link. Errors name the
path the caller gave, never the temporary.

>>> import tempfile, pathlib
>>> p = pathlib.Path(tempfile.mkdtemp()) / "a.txt"
>>> with atomic_write(p, "w") as f:
...     _ = f.write("hello")
>>> p.read_text()
'hello'
"""

from __future__ import annotations

import contextlib
import glob
import os
import stat
from collections.abc import Iterator
from pathlib import Path
from typing import IO, Any

__all__ = [
    "atomic_write",
    "check_out",
    "check_target",
    "check_writable",
    "clean_stale_temporaries",
    "write_text",
]


def _temporary(path: Path, pid: int) -> Path:
    return path.with_name(f".{path.name}.{pid}.tmp")


def _alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True


def clean_stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Remove the temporaries that killed writers of `path` left; returns those removed."""
    path = Path(path)
    removed = []
    for tmp in path.parent.glob(f".{glob.escape(path.name)}.*.tmp"):
        if not tmp.name.startswith(f".{path.name}."):
            continue
        pid = tmp.name[len(path.name) + 2 : -4]
        if pid.isdigit() and not _alive(int(pid)):
            with contextlib.suppress(OSError):
                tmp.unlink()
                removed.append(tmp)
    return removed


def _named(e: OSError, given: str | os.PathLike, target: Path) -> OSError:
    """`e` as the same kind of OSError naming the caller's path `given`, not the temporary
    (and the file `target` it names, if `given` is a symbolic link)."""
    why = e.strerror or str(e)
    if os.path.islink(given):
        why += f" (it is a symbolic link to {str(target)!r})"
    return type(e)(e.errno, why, str(given))


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "wb", **kwargs: Any) -> Iterator[IO]:
    """Open a temporary beside `path` for writing; on success it replaces `path` whole.

    `mode` is ``"wb"`` or ``"w"`` (text, UTF-8 unless `encoding` is given). On any error the
    temporary is removed and `path` is left as it was; an OSError of the writing itself (a
    missing folder, no permission, a full disk) names `path`. If `path` is a symbolic link
    (also a dangling one), the link's target is written and the link kept.
    """
    if mode not in ("wb", "w"):
        raise ValueError(f"atomic_write mode={mode!r}: use 'wb' or 'w'")
    given = path
    path = Path(os.path.realpath(path))  # through symbolic links, to the file they name
    if path.is_dir():
        raise IsADirectoryError(f"cannot write {given}: it is a folder")
    clean_stale_temporaries(path)
    tmp = _temporary(path, os.getpid())
    if mode == "w":
        kwargs.setdefault("encoding", "utf-8")
    try:
        f = open(tmp, mode, **kwargs)  # noqa: SIM115 (closed below, before the rename)
    except OSError as e:
        raise _named(e, given, path) from None
    try:
        yield f
        try:
            f.flush()
            os.fsync(f.fileno())
            f.close()
            if path.exists():  # keep the file's permissions (a private file stays private)
                os.chmod(tmp, stat.S_IMODE(os.stat(path).st_mode))
            os.replace(tmp, path)
        except OSError as e:
            raise _named(e, given, path) from None
    except BaseException:
        with contextlib.suppress(OSError):
            f.close()
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise
    with contextlib.suppress(OSError):  # make the rename itself durable (POSIX)
        fd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write a text file atomically (a failed write leaves the old file whole)."""
    with atomic_write(path, "w") as f:
        f.write(text)


def check_writable(folder: str | os.PathLike) -> None:
    """Create and remove a probe file in `folder`: an OSError if it cannot be written to
    (a real write, since permission bits do not stop root)."""
    probe = Path(folder) / f".multiped-lite-probe.{os.getpid()}"
    os.close(os.open(probe, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600))
    probe.unlink()


def check_target(path: Any, what: str = "path") -> Path:
    """`path` as a file `atomic_write` can write now (before the work that would write it):
    not a folder, in an existing folder (through a symbolic link: the target's folder) that
    can be written to; else a ValueError (TypeError for a non-path) naming `what` and it."""
    if isinstance(path, bytes) or not isinstance(path, str | os.PathLike):
        raise TypeError(f"{what}={path!r} must be a path (str or pathlib.Path)")
    if not str(path).strip():
        raise ValueError(f"{what}={str(path)!r} is not a path")
    real = Path(os.path.realpath(path))
    shown = f"{what}={str(path)!r}"
    if real.is_dir():
        raise ValueError(f"{shown} is a folder: give a file name in it")
    if not real.parent.is_dir():
        link = " (through a symbolic link)" if os.path.islink(path) else ""
        raise ValueError(f"{shown}: folder {str(real.parent)!r}{link} does not exist")
    try:
        check_writable(real.parent)
    except OSError as e:
        raise ValueError(f"{shown}: cannot write there ({e.strerror or e})") from None
    return Path(path)


def check_out(out: str | os.PathLike, names: tuple[str, ...] = (), what: str = "out") -> Path:
    """The output folder `out`, created now (before any work) and proven writable, with none
    of the files `names` to be written there a folder; else a ValueError naming it. Folders it
    created are removed again when it refuses."""
    out = Path(out)
    for p in (out, *out.parents):
        if p.is_symlink() and not p.exists():
            where = "" if p == out else f": {str(p)!r}"
            raise ValueError(
                f"{what}={str(out)!r}{where} is a symbolic link to a missing folder "
                f"({os.readlink(p)!r})"
            )
    created = [p for p in (out, *out.parents) if not p.exists()]
    try:
        if out.exists() and not out.is_dir():
            raise ValueError(f"{what}={str(out)!r} exists and is not a folder")
        for name in names:
            if (out / name).is_dir():
                raise ValueError(f"{what}={str(out)!r}: {name} is a folder, it cannot be written")
        try:
            out.mkdir(parents=True, exist_ok=True)
            check_writable(out)
        except OSError as e:
            raise ValueError(
                f"{what}={str(out)!r}: cannot write there ({e.strerror or e})"
            ) from None
    except ValueError:
        for p in created:  # deepest first
            try:
                p.rmdir()
            except OSError:
                break
        raise
    return out
