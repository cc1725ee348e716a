"""Static maps: a scenario rasterized into a Grid (raster.py), ROS map_server files (rosmap.py)."""
