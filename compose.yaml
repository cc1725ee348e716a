# One service per process plus a zenoh router, for multi-host use (docs/interfaces.md §1).
# On several machines: run `router` where every host can reach it and set WOLFNAV_CONNECT on the
# others to tcp/<router-host>:7447; each service below can run on any host.
# The recording lands in the `recordings` volume.
name: wolfnav

x-service: &service
  image: wolfnav:latest
  build: .
  environment:
    WOLFNAV_MODE: client
    WOLFNAV_CONNECT: tcp/router:7447
  depends_on: [router]
  restart: on-failure

services:
  router:
    image: eclipse/zenoh:1.10.2
    command: ["--listen", "tcp/0.0.0.0:7447", "--no-multicast-scouting"]
    ports: ["7447:7447"]

  recorder:
    <<: *service
    command: ["recorder", "--output", "/data/run.mcap", "--connect", "tcp/router:7447"]
    volumes: ["recordings:/data"]

  mapserver:
    <<: *service
    command: ["mapserver", "paper-s2", "--connect", "tcp/router:7447"]

  planner:
    <<: *service
    command: ["planner", "--planner", "gsgwo", "--scenario", "paper-s2", "--connect", "tcp/router:7447"]

  controller:
    <<: *service
    command: ["controller", "--controller", "idwa", "--scenario", "paper-s2", "--connect", "tcp/router:7447"]

  sim:
    # Leave this one out on a real robot: the robot (behind zenoh-bridge-ros2dds) publishes
    # odom and scan and takes cmd_vel instead.
    <<: *service
    command: ["sim", "paper-s2", "--rate", "1", "--connect", "tcp/router:7447"]

volumes:
  recordings:
