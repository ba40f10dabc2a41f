"""A Reorient goal request as the controller's core takes it."""

from sail_msgs.action import Reorient

from ..core.goals import Goal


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
