"""When the robot counts as off its plan: the one distance the planner and the controller share.

The planner service replans by itself when the robot is farther than STRAY_M from every segment
of its plan; in lockstep runs it does not, and the controller asks for that replan instead (the
replan handshake), so the two must agree on the distance. Neither imports the other: both read it
here, and measure it with wolfnav.world.geometry.distance_to_polyline.
"""

STRAY_M = 1.5  # the robot is this far from every segment of the plan: replan from where it is
