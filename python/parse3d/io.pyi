"""Type stubs of parse3d.io."""

import os

import numpy as np
import numpy.typing as npt

def read_image(path: str | os.PathLike[str]) -> npt.NDArray[np.uint8]:
    """The ``H x W x 3`` ``uint8`` RGB pixels of a PNG or JPEG file. OSError if unreadable, ValueError if not an
    image."""

def write_image(path: str | os.PathLike[str], image: npt.NDArray[np.uint8] | npt.NDArray[np.float32]) -> None:
    """Writes an ``H x W``, ``H x W x 3`` or ``H x W x 4`` image (``uint8``, or ``float32`` in [0, 1]) as PNG,
    atomically; the path must end in ``.png``."""
