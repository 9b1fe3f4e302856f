"""Before the motion: check a planned joint trajectory, find the grip it needs, retime it slip-safe, forecast it.

Free of ROS, built on the model's public API (``analyze``, ``Params``):

- :mod:`.plan`: a JointTrajectory as arrays (:class:`~.plan.JointPlan`) and
  its evaluation the way ``joint_trajectory_controller`` interpolates it;
- :mod:`.check`: :func:`~.check.check_plan` (Q_i over time, first slip,
  peak, verdict) and :func:`~.check.grip_needed` (widest safe finger gap);
- :mod:`.retime`: uniform time scaling and time-optimal retiming (toppra)
  with the grasp as a constraint, verified as the controller executes it;
- :mod:`.forecast`: what a running plan will ask of the grasp over the
  next horizon, and whether the measured joints still follow it.
"""
