"""`wolfnav report`: a run's metrics from its recording alone (metrics), and its figure (plot)."""
