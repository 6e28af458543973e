"""Frame preprocessing shared by the environment, the demonstrations and the recorder.

It must match how the human demonstrations were recorded: the pixel-wise max of
the last two RGB frames of a 4-frame window, OpenCV's RGB2GRAY, an area resize
to 84x84, then (for the paper's 88x88 input) a second area resize.
"""

from __future__ import annotations

import cv2
import numpy as np

DEMO_SIZE = 84


def observe(previous_rgb: np.ndarray, last_rgb: np.ndarray) -> np.ndarray:
    """uint8 ``[84, 84]`` grey frame from the last two RGB frames ``[210, 160, 3]``."""
    rgb = np.maximum(previous_rgb, last_rgb)
    grey = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    return cv2.resize(grey, (DEMO_SIZE, DEMO_SIZE), interpolation=cv2.INTER_AREA)


def resize_to_input(frame84: np.ndarray, input_size: int) -> np.ndarray:
    """Area resize of one or more ``[..., 84, 84]`` frames to ``input_size`` (no-op at 84)."""
    if input_size == frame84.shape[-1]:
        return frame84
    if frame84.ndim == 2:
        return cv2.resize(frame84, (input_size, input_size), interpolation=cv2.INTER_AREA)
    flat = frame84.reshape(-1, *frame84.shape[-2:])
    out = np.stack(
        [cv2.resize(f, (input_size, input_size), interpolation=cv2.INTER_AREA) for f in flat]
    )
    return out.reshape(*frame84.shape[:-2], input_size, input_size)
