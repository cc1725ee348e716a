"""Reading wolfnav's MCAP recordings, shared by report, replay and view (wolfnav.logs.reader)."""
