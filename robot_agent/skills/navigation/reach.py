"""Which free cells the planner's search can reach from a cell, without searching.

A* on the grid steps to the 4 neighbours and to the 4 diagonal ones, a diagonal step only when
both cells beside it are free: so any diagonal step can be made as two straight ones, and the
cells a search reaches from a free cell are exactly the free cells 4-connected to it. OpenCV
labels those components in about a millisecond (the robot loads it for its camera anyway);
an exhaustive search that finds no path takes a few hundred on the full grid.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt

BoolGrid = npt.NDArray[np.bool_]
Labels = npt.NDArray[np.int32]


def components(blocked: BoolGrid) -> Labels:
    """Per cell, the number of its 4-connected free component (0: blocked)."""
    import cv2  # loaded off the event loop by the agent's warm-up; here on first use only

    _, labels = cv2.connectedComponents((~blocked).astype(np.uint8), connectivity=4)
    return labels.astype(np.int32, copy=False)


def reachable(labels: Labels, start: tuple[int, int], goal: tuple[int, int]) -> bool:
    """Whether a search from the free cell ``start`` can reach ``goal``."""
    first = int(labels[start])
    return first != 0 and first == int(labels[goal])
