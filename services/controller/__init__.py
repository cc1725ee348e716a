"""The IDWA / DWA local controller core (paper Sec. 4 to 6): pure, numpy in, dataclasses out.

`make_controller("idwa" | "dwa", config)` gives a `Controller`; `Controller.step(Input) -> Output`.
The bus node (services/controller/node.py) turns messages into `Input` and `Output` into messages.

The names below are loaded on first use: `wolfnav run` reads the controller's command-line
variants (controller/variants.py) without paying for the core's numpy and scipy imports.
"""
from __future__ import annotations

import importlib

_WHERE = {"ControllerConfig": "wolfnav.controller.config"} | {
    name: "wolfnav.controller.core"
    for name in ("CONTROLLERS", "Controller", "CriticScore", "Input", "Output", "Scan", "Status", "make_controller")}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    if name in _WHERE:
        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
