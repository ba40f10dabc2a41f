"""The Reorient action's messages to and from the controller's core: a goal request as
the core takes it, its feedback and result as the action sends them."""

from sail_msgs.action import Reorient
from sail_ros_common import conversions as cv

from ..core.goals import Goal
from ..supervision.goal_io import Feedback, GoalResult


def goal_of(req: Reorient.Goal) -> Goal:
    """A Reorient goal request's numbers as the core takes them (SI units)."""
    return Goal(
        target_type=req.target_type, strategy=req.strategy,
        target_sun_angle_rad=req.target_sun_angle_rad,
        target_spin_axis=(req.target_spin_axis.x, req.target_spin_axis.y,
                          req.target_spin_axis.z),
        target_turn_angle_rad=req.target_turn_angle_rad,
        sector_angle_rad=req.sector_angle_rad,
        time_allowance_s=req.time_allowance.sec + req.time_allowance.nanosec * 1e-9,
        energy_budget_j=req.energy_budget_j)


def feedback_msg(feedback: Feedback) -> Reorient.Feedback:
    return Reorient.Feedback(
        remaining_error_rad=feedback.remaining_error_rad,
        time_elapsed=cv.duration_msg_ns(feedback.elapsed_ns),
        energy_j=feedback.energy_j, power_w=feedback.power_w, phase=int(feedback.phase))


def result_msg(result: GoalResult) -> Reorient.Result:
    return Reorient.Result(
        error_code=int(result.error_code), error_msg=result.error_msg,
        turn_time_s=float(result.turn_time_s), energy_j=float(result.energy_j),
        final_error_rad=float(result.final_error_rad),
        final_rate_rad_s=float(result.final_rate_rad_s),
        sector_angle_rad=float(result.sector_angle_rad))
