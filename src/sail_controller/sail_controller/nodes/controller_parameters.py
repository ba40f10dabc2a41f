"""The controller node's own parameters (besides the sail's model parameters): name,
default, description with unit, allowed range or values; and those settable while it
runs. Declared by :class:`~sail_controller.nodes.controller_node.ControllerNode` and
listed in docs/parameters.md."""

from ..core.goals import DEFAULT_MAX_DURATION_S

NODE_PARAMETERS = (
    ("control_period_s", 0.1, "Control period, s: must equal the plant's.", (1e-3, 1000.0)),
    ("model_source", "plant", "The controller's model of the sail: 'plant' takes the "
     "plant's sail_description (its parameters of the model that were set here must agree "
     "with it); 'parameters' uses its own parameters and says loudly where the plant's "
     "differ.", ("plant", "parameters")),
    ("attitude_source", "truth", "truth: attitude from sail_state; estimate: from the "
     "sensor_msgs/Imu on attitude_estimate (frame_id 'despun' for N, or one of "
     "body_frame_ids for B, which then needs sail_state's spin phase).",
     ("truth", "estimate")),
    ("body_frame_ids", ["body", "base_link"], "frame_ids that name the spinning body B in "
     "an attitude estimate (REP 105: base_link is the body).", None),
    ("estimate_tolerance_periods", 0.5, "A state is paired with the newest estimate stamped "
     "within this many control periods of it; with none, it waits.", (0.0, 1e6)),
    ("estimate_timeout_s", 10.0, "A goal ends NO_STATE when a state has waited this many "
     "wall seconds for its estimate, s.", (0.1, 3600.0)),
    ("energy_timeout_s", 30.0, "A goal ends NO_ENERGY when no energy report has come for "
     "this many wall seconds, s.", (0.1, 3600.0)),
    ("cancel_wait_s", 1.0, "A cancelled goal ends at the next state, or after this many "
     "wall seconds if none comes, s.", (0.0, 3600.0)),
    ("refusal_warn_s", 10.0, "/diagnostics says WARN while an input was refused less "
     "than this many wall seconds ago (the counts keep the history), s.", (0.0, 1e6)),
    ("arrive_tol_rad", 2e-3, "Closed loop: arrived when the error is below this, rad.",
     (1e-9, 1.0)),
    ("rate_tol_rad_s", 2e-5, "Closed loop: and the spin axis' rate is below this, rad/s.",
     (1e-12, 1.0)),
    ("command_valid_for_s", 5.0, "valid_until = the start of the command's last period "
     "(its stamp, or a schedule's last) + this, s (0: no limit).", (0.0, 1e6)),
    ("max_schedule_s", 1000.0, "The longest schedule commanded: a law that knows how long "
     "its decision stands (the paper's open-loop profiles: a bound; the closed loop on a "
     "free body: its own model's prediction) commands it until then, at most "
     "this (and at most the max_schedule_s the plant announces on sail_description: none "
     "announced, every period), and the plant steps through it "
     "without a rendezvous; 0 or one control period: every period, s.", (0.0, 1e6)),
    ("closed_loop_schedules", False, "Command the closed-loop laws on a free body (the "
     "paper's model, or the flywheel on board) in schedules too: each decision for as long "
     "as the law, flown ahead on its own model, decides the same (at most 100 periods; "
     "sail_controller/core/horizon.py). Off: they decide every period (the fault tests' "
     "timing under load is proven on that).", None),
    ("feedback_every", 10, "Publish action feedback every this many states (each period's, "
     "or inside a schedule the plant's telemetry states).", (1, 1000000)),
    ("energy_wait_s", 30.0, "Wall seconds to wait for the power monitor's report of the "
     "goal's last period before reporting the result, s.", (0.0, 600.0)),
    ("max_stamp_skew_s", 2.0, "Inputs stamped more than this before the controller's "
     "simulated time, or more than this plus one control period after it, are refused "
     "(widened by max_latency_s in realtime), s.", (0.0, 1e6)),
    ("max_latency_s", 0.5, "A realtime plant's messages may lag its /clock by this much "
     "wall time: the stamp windows widen by the simulated time that passes in it (the "
     "plant's speed factor times this), s.", (0.0, 60.0)),
    ("diagnostics_every", 10, "Publish /diagnostics every this many states.", (1, 1000000)),
    ("result_keep_s", 86400.0, "An ended goal's result is kept this long for a client to "
     "ask for it, in the node's clock (simulated time: rclpy's default of 900 s is 9 wall "
     "seconds at 100x, and a client that asked later got an empty result), s.",
     (1.0, 1e9)),
    ("state_timeout_s", 10.0, "A goal ends NO_STATE when no sail state has come for this "
     "many wall seconds (a stalled plant or clock), s.", (0.1, 3600.0)),
    ("max_goal_duration_s", DEFAULT_MAX_DURATION_S, "The longest a goal may run, simulated "
     "s: it ends TIMEOUT then (a shorter time allowance ends it first), and a goal whose "
     "planned turn is longer is INFEASIBLE before anything moves.", (1.0, 1e9)),
)

SETTABLE = ("arrive_tol_rad", "rate_tol_rad_s", "command_valid_for_s", "feedback_every",
            "energy_wait_s", "max_stamp_skew_s", "diagnostics_every", "state_timeout_s",
            "estimate_tolerance_periods", "estimate_timeout_s", "energy_timeout_s",
            "cancel_wait_s", "refusal_warn_s", "max_latency_s", "max_goal_duration_s",
            "max_schedule_s")
"""Thresholds, tolerances and timeouts: settable while the node runs. The others (the
control period, the attitude source, the model of the sail) are read-only."""
