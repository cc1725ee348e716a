"""Global planning: GWO/GSGWO/PSO optimizers (optimizers.py) and the grid planner (core.create_plan).

See README.md in this folder for the API and the readings of the paper taken.
"""
