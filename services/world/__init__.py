"""The neutral models that the simulator, the planner and the controller share (no bus, no pymunk).

    wolfnav.world.robot      the robot: footprint radius, speed and acceleration limits, lidar
    wolfnav.world.model      the world: bounds, obstacles and the robot of a scenario (dataclasses)
    wolfnav.world.scenario   scenario files: TOML in, validated Scenario out (docs/interfaces.md §5)
    wolfnav.world.motion     how the robot and the moving obstacles move, as functions of time
    wolfnav.world.geometry   signed distances to the shapes, distances along polylines, angles

Why a package of its own: these used to live in wolfnav.sim2d, so the controller and the planner,
which must run on a real robot, imported the simulator's package to know the robot's limits and
to read a scenario. The layers now are:

    neutral   wolfnav.errors, wolfnav.topics, wolfnav.mapgrid, wolfnav.replan, wolfnav.schemas,
              wolfnav.world
    bus       wolfnav.bus (over the neutral layer)
    sim       wolfnav.sim2d: neutral + bus only
    robot     wolfnav.planner, wolfnav.controller: neutral + bus, never wolfnav.sim2d and never each
              other (the map server's rasterizer is the planner's one other import, for the offline
              `wolfnav plan`); no pymunk, rerun or matplotlib
    the rest  mapserver, recorder, replay, report, viz, launcher, bench: what they need

wolfnav.world itself imports only wolfnav.errors. tests/test_import_rules.py keeps all of this.
The packaged scenario files stay in sim2d/scenarios/ (the project's layout); `scenario` finds
that folder without importing wolfnav.sim2d.
"""
