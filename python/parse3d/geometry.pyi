"""Type stubs of parse3d.geometry."""

import numpy as np
import numpy.typing as npt
