"""wolfnav: GSGWO global planning and IDWA local control over Eclipse Zenoh, ROS 2 messages in CDR.

The import package maps the project's folders: services/ is `wolfnav` itself (bus, planner,
controller, mapserver, recorder, replay, report, viz, launcher, bench, world), sim2d/ is
`wolfnav.sim2d` and schemas/ is `wolfnav.schemas`. The layers (who may import whom) are stated
in wolfnav.world's docstring.
"""

__version__ = "0.2.0"
