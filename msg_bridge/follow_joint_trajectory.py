"""``control_msgs/action/FollowJointTrajectory`` goals and results <-> the package's plans and refusals.

A goal's ``trajectory`` is read by :func:`msg_bridge.trajectory.plan_from_trajectory`;
the guard checks single-DOF joints only, so a goal with a
``multi_dof_trajectory`` is refused. A retimed goal keeps every field of the
original but its trajectory's points. A refusal
(slip_monitor.planning.guard.GoalRefused) becomes a result with the
matching ``error_code`` and the reason as ``error_string``.
:func:`feedback_message` is the cell's feedback.
"""

from control_msgs.action import FollowJointTrajectory

from msg_bridge.joint_state import ns_to_stamp
from msg_bridge.trajectory import plan_from_trajectory, trajectory_from_plan
from slip_monitor.planning.guard import GoalRefused, Refusal

ERROR_CODES = {Refusal.INVALID_GOAL: FollowJointTrajectory.Result.INVALID_GOAL,
               Refusal.INVALID_JOINTS: FollowJointTrajectory.Result.INVALID_JOINTS}


def plan_from_goal(goal):
    """JointPlan of a FollowJointTrajectory goal; GoalRefused (INVALID_GOAL) naming what is malformed."""
    if goal.multi_dof_trajectory.points or goal.multi_dof_trajectory.joint_names:
        raise GoalRefused('multi_dof_trajectory is not empty; the guard checks single-DOF joints only')
    try:
        return plan_from_trajectory(goal.trajectory)
    except ValueError as err:
        raise GoalRefused(f'trajectory: {err}') from None


def retimed_goal(goal, plan):
    """A copy of goal whose trajectory is plan (a JointPlan), stamped as the goal's trajectory was."""
    retimed = FollowJointTrajectory.Goal()
    for field in retimed.get_fields_and_field_types():
        setattr(retimed, field, getattr(goal, field))
    trajectory = trajectory_from_plan(plan)
    trajectory.header = goal.trajectory.header
    retimed.trajectory = trajectory
    return retimed


def refusal_result(refused):
    """The Result of a GoalRefused: its error code and its reason as error_string."""
    return FollowJointTrajectory.Result(error_code=ERROR_CODES[refused.refusal], error_string=str(refused))


def feedback_message(stamp_ns, names, positions):
    """Feedback of a controller that tracks exactly: desired = actual = positions (n,) [rad], error 0."""
    feedback = FollowJointTrajectory.Feedback(joint_names=list(names))
    feedback.header.stamp = ns_to_stamp(stamp_ns)
    feedback.desired.positions = feedback.actual.positions = [float(v) for v in positions]
    feedback.error.positions = [0.0] * len(names)
    return feedback
