# slip_monitor parameters: the thesis's set-up (ABB IRB 140, Schunk PG 70
# gripper, soft ball). Equation and table numbers are the thesis's.
# Loaded by the nodes with `--ros-args --params-file THIS_FILE` and by the
# model with slip_monitor.model.load_params(THIS_FILE).
# Units are SI unless a key says otherwise (_deg).
/**:
  ros__parameters:
    robot:
      # Where the robot model comes from: dh (the table below), urdf_file
      # (robot.urdf_file, relative to this file; ../urdf/irb140_pg70.urdf is
      # this same arm as URDF), or robot_description (the monitor node reads
      # the URDF that robot_state_publisher publishes). Optional: joints, the
      # arm joints in the order of the joint vector (default: the model's
      # order); base_xyz [m] and base_rpy_deg, the URDF root in the world.
      source: dh
      urdf_file: ''
      description_timeout: 10.0         # s the monitor waits for /robot_description
      # Prepended to the TF frames the contact outputs name (the finger
      # links), as robot_state_publisher's frame_prefix parameter.
      frame_prefix: ''
      # Standard DH table, Table 3.2 with the gripper's finger joint as link 7.
      # theta_i = joint_scale_i * q_i + theta_offset_i (revolute),
      # d_i     = joint_scale_i * q_i + d_i            (prismatic).
      # Joint 6 reads -26 deg at its true zero, hence the +26 deg offset;
      # d6 = 65 mm flange + 169.9 mm sensor and gripper = 234.9 mm (3.8.2).
      # Link 7 is the finger gap q7 [m]; each finger sits at d7 = q7 / 2.
      joint_type: [revolute, revolute, revolute, revolute, revolute, revolute, prismatic]
      a: [0.070, 0.360, 0.0, 0.0, 0.0, 0.0, 0.0]
      alpha_deg: [-90.0, 0.0, -90.0, 90.0, -90.0, -90.0, 0.0]
      d: [0.352, 0.0, 0.0, 0.380, 0.0, 0.2349, 0.0]
      theta_offset_deg: [0.0, -90.0, 0.0, 0.0, 0.0, 26.0, 0.0]
      joint_scale: [1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.5]
      gravity: [0.0, 0.0, -9.81]        # world (base) frame, z up [m/s^2]
    gripper:
      # The fingers in the robot model and the contact frames H_c1, H_c2 of
      # 3.8.2. The gap q7 is the sum of the finger joints (a mimicking joint
      # follows its leader). In finger i's frame: squeeze_axis_i is contact
      # i's normal into the object (contact x), approach_axis the approach
      # direction (contact z). The DH model names its fingers finger_1 and
      # finger_2 (frame 7 and its mirror along -z6).
      finger_links: [finger_1, finger_2]
      finger_joints: [finger_joint_1, finger_joint_2]
      squeeze_axis_1: [0.0, 0.0, -1.0]
      squeeze_axis_2: [0.0, 0.0, 1.0]
      approach_axis: [0.0, -1.0, 0.0]
      # d_c: contact point offset from the finger origin along the approach
      # direction (-y_7). The thesis gives no value; 0 puts the contacts on
      # the finger axis.
      contact_offset: 0.0
    object:
      diameter: 0.0527                  # d_e, equilibrium diameter (4.4)
      mass: 0.0802                      # m_b (4.5)
      # p_ob of F_ob(dd) = p4 dd^4 + p3 dd^3 + p2 dd^2 + p1 dd, dd = d_e - q7
      # (4.3, 4.6): highest power first, units N/m^4 ... N/m, no constant term.
      force_poly: [8.8273544e+7, -2.8474703e+6, 6.6616791e+4, 1.5130557e+2]
    friction:
      mu: 0.373                         # static coefficient (4.7), from the load cell
      contact_radius_c: 8.8458815e-3    # c of a = c N^gamma (3.18, 4.8) [m/N^gamma]
      contact_radius_gamma: 0.3013398   # gamma (4.9)
      pressure_exponent: 4.0            # k of the pressure profile (3.19); 4 gives 0.635 mu a N
    simulation:
      mode: direct                      # direct | reference (3.8.3)
      wrench_solver: exact              # exact | osqp (QP 3.15)
      # Baumgarte alpha = 1 / T_stab (3.8.3). The thesis gives no value;
      # T_stab = 10 ms keeps the twist constraint error small without making
      # the ODE stiff at h = 1 ms (alpha * h = 0.1).
      baumgarte_alpha: 100.0
      # Full Baumgarte: beta [1/s^2] pulls the object back onto the grasp
      # pose (k_dot + alpha k + beta e = 0; alpha^2 / 4 = 2500 damps it
      # critically). Reference mode starts from the grasp's pose and twist,
      # so only integration error is left to correct: about 1e-9 rad over a
      # second at h = 1 ms, which beta turns into a beta-fold acceleration
      # error (1e-7 of the wrenches at 2500). 0 keeps the thesis's numbers.
      baumgarte_beta: 0.0
      step: 0.001                       # RK4 step h [s], reference mode
    estimation:
      # Offline: cubic smoothing spline (MATLAB spaps semantics) with this
      # tolerance in % of each joint's range (3.8.1): 0.002 for the linear
      # motions, 5e-4 for the throws (Ch. 6). Read as an RMS deviation of
      # tolerance_pct / 100 * range, i.e. spaps's error bound
      # E <= (tolerance_pct / 100 * range)^2 * duration (doc/estimation.md).
      tolerance_pct: 0.002
      # Online: the same spline over a sliding window, with a fixed smoothing
      # that halves a sinusoid at online_cutoff. The spline's zero-curvature ends bias
      # q_dd over about 0.7 / online_cutoff s (14 ms at 50 Hz; q_dd is 0 at
      # delay 0), hence the delay. At 250 Hz, 1e-5 rad noise, a 0.5-3 Hz chirp
      # the q_dd RMS error is 1.5 % of q_dd's RMS (bench/bench_smoothing.py).
      window: 32                        # online sliding window [samples]
      delay: 0.02                       # online estimate this far behind the newest sample [s]
      max_gap: 0.25                     # a longer gap resets the online estimator [s]
      online_cutoff: 50.0               # online smoothing: half gain at this frequency [Hz]
