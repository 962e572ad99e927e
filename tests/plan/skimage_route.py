#!/usr/bin/env python3
# Oracle for the planner's stage 1 (tests/plan/plan_grid_test.cc): scikit-image's
# route_through_array (MCP_Geometric: step cost = length * (cost[a] + cost[b]) / 2, length 1 or
# sqrt(2)) on a float64 raw grid, inf = impassable.
# usage: skimage_route.py GRID.f64 WIDTH HEIGHT 8|4 sx,sy,gx,gy [...]; prints one cost per pair
import sys

import numpy as np
from skimage.graph import route_through_array

grid = np.fromfile(sys.argv[1], dtype=np.float64).reshape(int(sys.argv[3]), int(sys.argv[2]))
fully = sys.argv[4] == "8"
for pair in sys.argv[5:]:
    sx, sy, gx, gy = (int(v) for v in pair.split(","))
    try:
        _, cost = route_through_array(grid, (sy, sx), (gy, gx), fully_connected=fully,
                                      geometric=True)
    except ValueError:  # "no minimum-cost path was found"
        cost = float("inf")
    print(repr(float(cost)))
