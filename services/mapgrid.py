"""An occupancy grid as numpy, the shape nav_msgs/OccupancyGrid carries.

Row-major, row 0 at the origin's y (ROS convention: cell (r, c) covers
x in [ox + c*res, ox + (c+1)*res), y in [oy + r*res, oy + (r+1)*res)).
Values as ROS: 0 free, 100 occupied, -1 unknown.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Grid:
    data: np.ndarray  # int8, shape (height, width)
    resolution_m: float
    origin: tuple[float, float]  # world (x, y) of cell (0, 0)'s corner

    @property
    def height(self) -> int:
        return int(self.data.shape[0])

    @property
    def width(self) -> int:
        return int(self.data.shape[1])

    def occupied(self) -> np.ndarray:
        """Boolean mask; unknown counts as occupied (a planner must not drive into the unknown)."""
        return (self.data >= 50) | (self.data < 0)

    def world_to_cell(self, xy: np.ndarray) -> np.ndarray:
        """(..., 2) world points -> (..., 2) integer (row, col); may fall outside the grid."""
        xy = np.asarray(xy, dtype=float)
        col = np.floor((xy[..., 0] - self.origin[0]) / self.resolution_m).astype(np.int64)
        row = np.floor((xy[..., 1] - self.origin[1]) / self.resolution_m).astype(np.int64)
        return np.stack([row, col], axis=-1)

    def cell_centers(self) -> tuple[np.ndarray, np.ndarray]:
        """World x of each column's center, world y of each row's center."""
        xs = self.origin[0] + (np.arange(self.width) + 0.5) * self.resolution_m
        ys = self.origin[1] + (np.arange(self.height) + 0.5) * self.resolution_m
        return xs, ys
