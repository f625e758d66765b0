"""Animations from rendered frames (headless: Pillow writes the GIF)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np


def save_gif(frames: Sequence[np.ndarray], path: str | Path, fps: float = 4.0) -> Path:
    """Write RGB frames (each (height, width, 3) uint8) as a looping GIF at `fps`."""
    from PIL import Image

    if not frames:
        raise ValueError("no frames to write: render with render_mode='rgb_array'")
    images = []
    for k, f in enumerate(frames):
        a = np.asarray(f)
        if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
            raise ValueError(f"frame {k} must be (height, width, 3) uint8, got {a.shape} {a.dtype}")
        images.append(Image.fromarray(a))
    path = Path(path)
    images[0].save(
        path,
        save_all=True,
        append_images=images[1:],
        duration=max(20, round(1000.0 / fps)),
        loop=0,
    )
    return path
