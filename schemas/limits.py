"""The bounds the bus holds messages to (wolfnav.schemas.validate checks them), apart from the
codec: code that makes messages offline (`wolfnav plan`'s grid) keeps to them without loading the
ROS type store."""
from __future__ import annotations

WORLD_LIMIT_M = 10_000.0  # |x|, |y|, |z| of any position [m]
MAX_PATH_POSES = 100_000
MAX_PATH_LENGTH_M = 50_000.0  # a 5 cm resampling of the longest path: 10^6 points, 16 MB
MAX_GRID_CELLS = 25_000_000  # 250 m x 250 m at 5 cm; the mapserver refuses to make more (mapserver.raster)
MIN_RESOLUTION_M, MAX_RESOLUTION_M = 1e-3, 100.0
MAX_BEAMS = 100_000
MAX_SPEED_MPS = 100.0
MAX_TURN_RPS = 100.0
MAX_MARKERS = 100_000
