"""Animations from rendered frames (headless: Pillow writes the GIF)."""

from __future__ import annotations

import math
import numbers
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from multiped_lite.files import atomic_write


def check_gif_path(path: str | Path) -> Path:
    """`path` where a GIF may be written: its folder exists and it is not a folder or a
    non-empty file of another kind (which it would overwrite); else a ValueError naming it.
    A symbolic link is judged by the file it points to (that file is what gets written)."""
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"cannot write the GIF {str(path)!r}: it is a folder")
    if path.is_symlink() and not path.exists() and not Path(os.path.realpath(path)).parent.is_dir():
        raise ValueError(
            f"cannot write the GIF {str(path)!r}: it is a symbolic link to a missing folder "
            f"({os.readlink(path)!r})"
        )
    if not path.parent.is_dir():
        raise ValueError(
            f"cannot write the GIF {str(path)!r}: folder {str(path.parent)!r} is missing"
        )
    if path.exists():
        try:
            with open(path, "rb") as f:
                head = f.read(6)
        except OSError as e:
            raise ValueError(f"cannot write the GIF {str(path)!r}: {e.strerror}") from None
        if head not in (b"", b"GIF87a", b"GIF89a"):
            raise ValueError(
                f"cannot write the GIF {str(path)!r}: a file that is not a GIF is there"
            )
    return path


def save_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = 4.0) -> Path:
    """Write RGB frames (each (height, width, 3) uint8) as a looping GIF at `fps`, atomically
    (see `check_gif_path` for the paths it refuses)."""
    from PIL import Image

    if isinstance(fps, bool) or not isinstance(fps, numbers.Real) or not 0 < fps < math.inf:
        raise ValueError(f"fps={fps!r} must be a positive number of frames per second")
    frames = list(frames)
    if not frames:
        raise ValueError("no frames to write: render with render_mode='rgb_array'")
    path = check_gif_path(path)
    images, shape = [], None
    for k, f in enumerate(frames):
        a = np.asarray(f)
        if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
            raise ValueError(f"frame {k} must be (height, width, 3) uint8, got {a.shape} {a.dtype}")
        if shape is not None and a.shape != shape:
            raise ValueError(f"frame {k} has shape {a.shape}, frame 0 {shape}: all must match")
        shape = a.shape
        images.append(Image.fromarray(a))
    with atomic_write(path, "wb") as out:
        images[0].save(
            out,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=max(20, round(1000.0 / fps)),
            loop=0,
        )
    return path
