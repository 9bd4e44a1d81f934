"""Type stubs of parse3d.model (see model.py)."""

from os import PathLike
from typing import Dict, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

from .layout import Layout

ImageLike = Union[npt.NDArray[np.uint8], npt.NDArray[np.float32], str, "PathLike[str]"]

class LayoutModel:
    """A layout network checked against its contract, with pre-processing and the layout fitter."""

    def __init__(
        self,
        path: Optional[Union[str, "PathLike[str]"]] = None,
        contract: Optional[str] = None,
        threads: Optional[int] = None,
        input_name: Optional[str] = None,
        outputs: Optional[str] = None,
        logits: Optional[bool] = None,
        align: bool = True,
        flip_tta: bool = False,
        camera_height_m: float = ...,
        mode: str = "auto",
    ) -> None:
        """``camera_height_m`` defaults to 1.6 (``DEFAULT_CAMERA_HEIGHT_M``); ``camera_height=`` is a deprecated
        alias of it (DeprecationWarning)."""
    @property
    def contract(self) -> str:
        """The contract the model runs under, e.g. ``"layout-1d"``."""
    @property
    def input_shape(self) -> Tuple[int, int, int, int]:
        """The input shape ``(1, C, H, W)`` the model is fed."""
    def predict(self, image: ImageLike) -> Layout:
        """The fitted room of a panorama, in the frame of the aligned panorama, with its frames (``level``, the
        room in the level frame of the input; ``aligned_from_input``, ...) and the aligned panorama."""
    def predict_raw(
        self, image: ImageLike, line_map: Optional[ImageLike] = None, flip_tta: bool = False
    ) -> Dict[str, npt.NDArray[np.float32]]:
        """The network outputs by contract role (heat maps as probabilities)."""
    def predict_to_folder(
        self, image: ImageLike, folder: Union[str, "PathLike[str]"], save_raw: bool = False
    ) -> Layout:
        """``predict``, also writing the files ``parse3d layout`` writes for one image into ``folder``
        (aligned.png, align.json, layout.json, layout_level.json, level.png when tilted, layout.glb, overlay.png;
        with ``save_raw`` the outputs as .npy)."""

def output_names(paths: Sequence[Union[str, "PathLike[str]"]]) -> list[str]:
    """The output folder names ``parse3d layout`` gives ``paths``: each file's stem, made unique with ``-2``,
    ``-3``, ... in input order when stems repeat."""

__all__ = ["LayoutModel", "output_names"]
