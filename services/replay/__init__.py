"""`wolfnav replay`: a recording back onto the bus with its timing (core: the schedule; cli: the node)."""
