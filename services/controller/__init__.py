"""The IDWA / DWA local controller core (paper Sec. 4 to 6): pure, numpy in, dataclasses out.

`make_controller("idwa" | "dwa", config)` gives a `Controller`; `Controller.step(Input) -> Output`.
The bus node (services/controller/node.py) turns messages into `Input` and `Output` into messages.
"""
from wolfnav.controller.config import ControllerConfig
from wolfnav.controller.core import CONTROLLERS, Controller, CriticScore, Input, Output, Scan, Status, make_controller

__all__ = ["CONTROLLERS", "Controller", "ControllerConfig", "CriticScore", "Input", "Output", "Scan", "Status",
           "make_controller"]
