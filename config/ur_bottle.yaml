# slip_monitor parameters: a UR-like arm (urdf/ur_like_adaptive.urdf,
# SYNTHETIC: UR5e-like DH lengths, no vendor file) with an adaptive
# two-finger gripper (2F-85-like) holding a 1 kg bottle (a cylinder) from
# above, 60 mm above its centre of mass.
# Copy this file and change what differs in your cell; every key the file
# leaves out keeps its default (config/irb140_pg70_ball.yaml documents them).
#
# Caveats (check each against your set-up before trusting a prediction):
# - The grip force is measured: effort_scale * effort + effort_offset of the
#   first finger joint's effort in joint_states. The scale below (1 N per unit)
#   is a placeholder: calibrate it against a load cell between the pads, as a
#   gripper driver's "effort" is rarely newtons at the pads (an adaptive
#   finger's linkage changes the ratio with the gap). A reading older than
#   stale_after counts as stale and the set force stands in (on_stale).
# - The arm is UR5e-like in its DH lengths only; use your robot's calibrated
#   URDF (robot.source: robot_description) for real work.
# - A flat pad on a cylinder touches along a line, not a disc: the 10 mm
#   disc pad and k = 2 profile are a stand-in, so m_n,max is an estimate.
# - mu = 0.6 is typical of silicone pads on PET, not measured.
# - Gripped from above, the CoM lies on the approach axis below the grasp:
#   held still and upright, the weight loads the pads in shear only; tilting
#   or swinging the bottle adds torsion about the closing axis.
# - The bottle's liquid sloshes: a rigid 1 kg cylinder is the best case.
/**:
  ros__parameters:
    robot:
      source: urdf_file
      urdf_file: ../urdf/ur_like_adaptive.urdf
      gravity: [0.0, 0.0, -9.81]
    gripper:
      finger_links: [left_pad, right_pad]
      finger_joints: [left_finger_joint, right_finger_joint]
      squeeze_axis_1: [0.0, -1.0, 0.0]
      squeeze_axis_2: [0.0, 1.0, 0.0]
      approach_axis: [0.0, 0.0, 1.0]
      contact_offset: 0.0
      grip_force:
        source: measured
        force: 60.0                     # N, stands in for a stale or missing reading
        max_force: 235.0                # N, the 2F-85's most: bounds the advice
        effort_joint: left_finger_joint
        effort_scale: 1.0               # N per unit of effort: calibrate (see above)
        effort_offset: 0.0              # N
        stale_after: 0.1                # s
        on_stale: fallback              # fallback (use force) | skip (answer nothing for the sample)
    object:
      # A 1 kg cylinder, radius 35 mm, 250 mm long, its axis along the
      # approach (grasp z); the fingers close across its diameter (70 mm).
      mass: 1.0
      inertia: cylinder
      radius: 0.035
      length: 0.25
      axis: z
      com_offset: [0.0, 0.0, 0.06]      # m: the CoM 60 mm further along the approach, below the grasp
    friction:
      mu: 0.6
      patch: fixed
      pad_radius: 0.010                 # m
      pressure_exponent: 2.0
      limit: limit_surface
    sim_cell:
      # The physics cell (slip-monitor score --params, closed-loop --params): the
      # arm's home, the gripper pointing down over the table.
      initial_joints_deg: [0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
    cell:
      max_gap: 0.085                    # [m] the 2F-85's stroke: the 70 mm bottle fits
