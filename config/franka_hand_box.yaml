# slip_monitor parameters: a Franka-like arm (urdf/franka_like.urdf, SYNTHETIC:
# the Panda's published joint origins, no vendor file) with a force-controlled
# parallel hand holding a rigid 0.5 kg box by its end.
# Copy this file and change what differs in your cell; every key the file
# leaves out keeps its default (config/irb140_pg70_ball.yaml documents them).
# Load with --ros-args --params-file THIS_FILE, or slip_monitor.model.load_params.
#
# Caveats (check each against your set-up before trusting a prediction):
# - The grip force is the hand's set force (gripper.grip_force.force), not a
#   measurement: set it to what your grasp action commands (the monitor takes
#   it as a run-time parameter); a hand that loses force silently is not seen.
# - mu = 0.5 and the pad radius are typical of rubber pads on cardboard, not
#   measured: measure mu (slip-monitor calibrate) for your pads and object.
# - The pads are modelled as rigid discs of radius 8 mm with a k = 4
#   pressure profile; the Franka's pads are rectangular, so m_n,max is an
#   estimate. The exact limit surface (friction.limit) is used, so combined
#   translation + torsion is not predicted late.
# - The box's CoM offset and inertia are nominal (a uniform box): a filled
#   box's CoM may sit elsewhere; the CoM offset is the largest lever on torsion.
/**:
  ros__parameters:
    robot:
      source: urdf_file
      urdf_file: ../urdf/franka_like.urdf
      gravity: [0.0, 0.0, -9.81]
    gripper:
      # Contact i sits d_c = 45 mm out along the hand's approach axis (z) from
      # its finger's origin; its normal points to the other finger.
      finger_links: [panda_leftfinger, panda_rightfinger]
      finger_joints: [panda_finger_joint1, panda_finger_joint2]
      squeeze_axis_1: [0.0, -1.0, 0.0]
      squeeze_axis_2: [0.0, 1.0, 0.0]
      approach_axis: [0.0, 0.0, 1.0]
      contact_offset: 0.045
      grip_force:
        source: constant                # the hand holds a set force, whatever the gap
        # N, the grasp action's force; settable at run time. Held still, the 30 mm lever alone
        # needs about 30 N to stay inside the limit (the weight's torsion is 0.074 N m per pad
        # against m_n,max = 0.635 mu a F); 40 N leaves a margin at rest that a brisk move uses up.
        force: 40.0
        max_force: 70.0                 # N, the Franka Hand's continuous force: bounds the advice
    object:
      # A 0.5 kg box 100 x 50 x 150 mm (x, closing y, approach z), held by its
      # end: the CoM lies 40 mm beyond the grasp centre along the approach
      # axis and 30 mm across it (grasp x), so its weight twists the pads.
      mass: 0.5
      inertia: box
      size: [0.10, 0.05, 0.15]          # m; size[1] = 50 mm is the width the fingers close on
      com_offset: [0.03, 0.0, 0.04]     # m, grasp frame
    friction:
      mu: 0.5
      patch: fixed                      # a rigid pad: the contact radius does not grow with N
      pad_radius: 0.008                 # m
      pressure_exponent: 4.0
      limit: limit_surface
    sim_cell:
      # The physics cell (slip-monitor score --params, closed-loop --params): the
      # arm's home, the Panda's ready pose with the hand pointing down.
      initial_joints_deg: [0.0, -45.0, 0.0, -135.0, 0.0, 90.0, 45.0]
