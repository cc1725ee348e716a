"""The planners by name, apart from the planner core: `wolfnav run` and `wolfnav compose` offer
them as choices without importing scipy and numba."""
from __future__ import annotations

# planner name -> optimizer name in wolfnav.planner.optimizers
# "gsgwo" = our default reading (Smax = 10), planned as the paper plans (W fixed, straight-line
# pack, r + margin); "gsgwo-paper" = the strict readings (Table 2's Smax = 20), planned the same way;
# "gsgwo-guided" = gsgwo's optimizer around the guide on the costmap: what gsgwo, gwo and pso hand a
# request to when they find no room (PlannerConfig.fallback); for every plan only when asked, as its
# routes through the soft zone are run into by movers more often on paper-dyn (planner README).
PLANNERS = {"gsgwo": "gsgwo", "gsgwo-guided": "gsgwo", "gsgwo-paper": "gsgwo-paper", "gwo": "gwo", "pso": "pso"}
GUIDED = ("gsgwo-guided",)  # the planners that plan on the costmap around the guide
