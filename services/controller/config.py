"""Controller configuration: one typed, validated dataclass; units in the names.

Defaults follow the paper's Table 4 (through `wolfnav.world.robot.RobotLimits`) where it gives a value;
every other value is ours and the README says why.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

from wolfnav.errors import InputError
from wolfnav.params import param
from wolfnav.controller.tracking import TrackerConfig
from wolfnav.world.robot import RobotLimits


# Fields a parameters file's `controller` section leaves out: the `robot` section fills them.
PARAMS_SKIP = ("limits", "robot_radius_m", "goal_tolerance_m")
# the on/off fields: each must be a bool (a number there is a mistake, not a weight)
SWITCHES = ("adaptive_speed", "path_offset", "stop_hypothesis", "turn_back_hypothesis", "evade_escape",
            "brake_steering", "braking_admissibility")


@dataclass(frozen=True)
class ControllerConfig:
    limits: RobotLimits = param(RobotLimits(), "Table 4, braking ours (wolfnav.world.robot)")
    robot_radius_m: float = param(0.2, "the disc footprint (the robot description's radius_m)")
    safety_margin_m: float = param(0.05, "R_c = radius + this in (26) (dense gaps); covers the distance-field error")
    contact_margin_m: float = param(0.1, "a rollout pose nearer than this (and nearer than now) is a contact")
    contact_slack_m: float = param(0.03, "inside the contact margin, a pose may be this much nearer than now (not below safety_margin_m)")
    contact_time_s: float = param(2.0, "a pair is admissible only with no contact within this time (and (24))")

    # sampling and rollouts (Sec. 4)
    control_period_s: float = param(0.1, "Δt of (21) and (23), Table 4")
    horizon_s: float = param(3.0, "constant (v, ω) rollout length: 30 steps of Δt")
    v_samples: int = param(20, "speeds sampled across the dynamic window (22)")
    w_samples: int = param(21, "odd, so that ω = 0 sits in a centred window")
    grid_resolution_m: float = param(0.05, "local distance field cell")

    # critic weights (25), (33); every term is normalised over the candidates first
    heading_weight: float = param(1.0, "α of (25) and (33), Head")
    clearance_weight: float = param(0.8, "β of (25) and (33), Obs")
    speed_weight: float = param(0.6, "γ of (25), Vel (dwa); ξmax of (29) for idwa")
    path_weight: float = param(0.8, "φ of (33), Mis")
    clearance_cap_m: float = param(1.0, "Obs: clearance beyond this is as good as this (and not computed)")

    # adaptive speed weight (26)-(29)
    xi_min: float = param(0.15, "ξ in a dense area right at the robot")
    dense_gap_factor: float = param(2.0, "a gap is dense when D_ab <= factor * 2 * R_c (paper: factor 1)")
    cluster_join_m: float = param(0.12, "adjacent returns closer than this belong to one obstacle")
    dense_sector_rad: float = param(math.pi / 2, "half-angle of the sector ahead that (27) looks at")
    safety_gamma: float = param(0.4, "γ of (28): Ds = γ · vmax² / (2 · va)")

    # offset term (30)-(32)
    path_resample_m: float = param(0.05, "spacing the global path is resampled to for Mis (30)")

    # fusion (Sec. 6) and goal checking
    local_goal_radius_m: float = param(0.5, "switch to the next key node inside this radius")
    pass_radius_m: float = param(1.5, "... or when past the node and this close to it")
    goal_tolerance_m: float = param(0.25, "the robot description's goal_tolerance_m")
    goal_reach_fraction: float = param(0.5, "a rollout within this fraction of the tolerance has reached the goal")
    goal_approach_radius_m: float = param(1.5, "within this of the goal: aim at it, and the turning cap applies")

    # input freshness
    stale_after_s: float = param(0.5, "odometry further than this off the scan: stale_input")

    # stuck handling (recovery.py)
    stuck_window_s: float = param(5.0, "no progress over this long: recovering")
    stuck_progress_m: float = param(0.1, "... progress being less than this")
    recovery_turn_rad: float = param(math.pi / 2, "a recovery turns in place at most this far")
    recovery_timeout_s: float = param(8.0, "a recovery gives up after this long")
    max_recoveries: int = param(3, "recoveries without progress before stuck")
    # nothing admissible (core._committed_brake, ours): the brake's arc may bend, within the yaw
    # acceleration, to the one that meets the contact margin latest; off: the last commanded arc
    brake_steering: bool = param(True, "nothing admissible: brake on the freest arc the yaw acceleration reaches")

    # ablation switches (idwa only)
    adaptive_speed: bool = param(True, "ξ of (29); off: fixed speed_weight")
    path_offset: bool = param(True, "Mis of (30)-(32); off: φ = 0")

    # moving obstacles (ours, beyond the paper; tracking.py): track lidar clusters and predict them
    # along the rollouts at constant velocity. None: on for idwa, off for dwa (the Sec. 4 baseline).
    predict_motion: bool | None = param(None, "null: on for idwa, off for dwa")
    stop_wait_s: float = param(1.0, "a braking path must stay clear of the predicted tracks this long after the halt")
    prediction_growth_mps: float = param(0.1, "a predicted disc's radius grows this much per second ahead")
    stop_hypothesis: bool = param(True, "the braking check also holds every moving track still where it is now ...")
    stop_hypothesis_above_mps: float = param(0.8, "... while the robot is faster than this")
    turn_back_hypothesis: bool = param(True, "the braking check also runs every moving track back the way it came (a patrol turning)")
    evade_escape: bool = param(True, "evading (every braking path run into): a pair's way out accelerated on its arc counts too")
    pass_margin_m: float = param(0.3, "every braking path run into: go on through if held on it keeps this much further off")
    tracking: TrackerConfig = param(TrackerConfig(), "the lidar tracker of moving obstacles (ours, tracking.py)")
    # a fresh tracker (a restarted controller) knows no mover yet: the speed is capped until it has this many scans
    warmup_scans: int = param(3, "a fresh tracker (a restart): the speed is capped until it has this many scans")
    warmup_speed_mps: float = param(0.5, "... at this speed (the window's braking limit still holds)")

    # safety (ours, an addition: safety.py). braking_admissibility: a pair is admissible only if, held one
    # period and braked at the limit, the robot halts before every static point (24) and outside every
    # tracked mover's swept area; nothing admissible: brake, never go on through or evade.
    braking_admissibility: bool = param(False, "a pair only if it can halt before static points and outside movers' swept areas (opt-in)")
    sweep_ahead_s: float = param(1.0, "the swept area at time τ: where the mover goes over [τ, τ + this]")
    uncertainty_k: float = param(2.0, "the swept area grows by this many standard errors of the track's velocity")
    sweep_buffer_m: float = param(0.2, "pairs keeping this much beyond the contact margin off swept areas come first")

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("limits", "predict_motion", "tracking") + SWITCHES:
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"must be a finite number, got {value!r}", field=f.name)
            if value < 0:
                raise InputError(f"must not be negative, got {value}", field=f.name)
        if self.predict_motion is not None and not isinstance(self.predict_motion, bool):
            raise InputError("must be true, false or None (the controller's default)", field="predict_motion")
        for name in SWITCHES:
            if not isinstance(getattr(self, name), bool):
                raise InputError("must be true or false", field=name)
        if not isinstance(self.tracking, TrackerConfig):
            raise InputError("must be a TrackerConfig", field="tracking")
        for name in ("control_period_s", "horizon_s", "grid_resolution_m", "path_resample_m",
                     "robot_radius_m", "clearance_cap_m"):
            if getattr(self, name) <= 0:
                raise InputError("must be positive", field=name)
        if isinstance(self.warmup_scans, float) and not self.warmup_scans.is_integer():
            raise InputError("must be an integer", field="warmup_scans")
        for name in ("v_samples", "w_samples"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 2:
                raise InputError("must be an integer >= 2", field=name)
        if self.xi_min > self.speed_weight:
            raise InputError("must not exceed speed_weight (ξmax)", field="xi_min")
        lim = self.limits
        if lim.max_speed_mps < lim.min_speed_mps:
            raise InputError("max_speed_mps below min_speed_mps", field="limits")
        if min(lim.max_accel_mps2, lim.max_decel_mps2, lim.max_yaw_accel_rps2, lim.max_yaw_decel_rps2) <= 0:
            raise InputError("accelerations and decelerations must be positive", field="limits")

    @property
    def steps(self) -> int:
        """Rollout steps of Δt over the horizon (30 for 3 s at 0.1 s)."""
        return max(1, int(round(self.horizon_s / self.control_period_s)))

    @property
    def inflation_m(self) -> float:
        """R_c of (26): the disc plus its margin."""
        return self.robot_radius_m + self.safety_margin_m
