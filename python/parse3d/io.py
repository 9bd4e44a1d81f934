"""Image files (implemented in Rust, through parse3d's own image loader): ``read_image(path)`` returns an
``H x W x 3`` ``uint8`` RGB array of a PNG or JPEG file; ``write_image(path, image)`` writes an ``H x W``,
``H x W x 3`` or ``H x W x 4`` array (``uint8``, or ``float32`` in [0, 1]) as PNG.
"""

from ._native import io as _io

__all__ = [name for name in dir(_io) if not name.startswith("_")]
globals().update({name: getattr(_io, name) for name in __all__})
