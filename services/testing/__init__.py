"""wolfnav's testing kit: headless integration tests and replay tests of your own, in a few lines
(docs/testing.md). Installed with wolfnav; its pytest plugin (wolfnav.testing.plugin, entry point
`pytest11`) gives the fixtures `wolfnav_launch`, `wolfnav_router` and `wolfnav_bus`.

    from wolfnav.testing import Launch, UserNode, BusClient, assert_reached, assert_no_contact, assert_replay
"""
from wolfnav.testing.client import BusClient
from wolfnav.testing.launch import Launch, LaunchError, UserNode
from wolfnav.testing.replay import (Divergence, ReplayResult, assert_replay, check_replay, compare,
                                    first_difference, replay_handler, replay_live)
from wolfnav.testing.verdicts import (Verdict, assert_clearance, assert_no_contact, assert_path_length,
                                      assert_reached, verdict)

__all__ = ["BusClient", "Launch", "LaunchError", "UserNode", "Divergence", "ReplayResult", "assert_replay",
           "check_replay", "compare", "first_difference", "replay_handler", "replay_live", "Verdict",
           "assert_clearance", "assert_no_contact", "assert_path_length", "assert_reached", "verdict"]
