# Default settings of slip_monitor_node (monitor), slip_replay_node (replay),
# slip_guard_node and slip-monitor check-plan (guard), and slip-monitor demo
# (demo); the model's parameters are in irb140_pg70_ball.yaml. Each node reads these first, then the files given
# with --ros-args --params-file, then -p overrides. Descriptions and allowed
# ranges: slip_monitor/settings.py (the manual's tables in doc/ are generated from it).
/**:
  ros__parameters:
    monitor:
      joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
      gripper_joint: gripper_finger_gap
      finger_gap: 0.0457                # q7 [m]: Table 5.1's most common gap
      gap_min: 0.001                    # [m]: a closed PG 70 reads 0; 1 mm holds no object worth modelling
      gap_bound: 0.5                    # [m]: far beyond any parallel gripper's stroke
      joint_bound: 12.6                 # [rad]: two turns, beyond any arm joint's range (IRB 140 axis 6: +-400 deg)
      window_span: 0.128                # [s]: 32 samples at 250 Hz, as estimation.window
      window_capacity: 2000             # 0.128 s up to 15 kHz
      max_latency: 0.02                 # [s] stamp -> answer
      decimate: true                    # a backlog is answered at its newest max_batch samples
      max_batch: 16                     # one model run for up to 16 samples: about 3 ms on one core
      backlog_age: 0.003                # [s]: older backlog samples are decimated; keeps 1 kHz under 5 ms p99
      output_period: 0.004              # [s]: 250 Hz per-contact topics; ~/state every sample
      expected_rate: 0.0                # [Hz]: Fast DDS gives sequence numbers, so losses are counted anyway
      strict_parameters: false
      warn_quality: 0.8
      advice_target: 0.5                # half the friction limit, as a margin
      advice_period: 0.02               # [s] of sample time: 50 Hz is plenty for a gripper
      warn_probability: 0.001           # P(slip) WARN level (doc/uncertainty.md)
      advice_probability: 0.0           # P(slip) target of the advice; 0: advice_target
      advice_joint: gripper_finger_gap
      qos_reliability: best_effort      # matches best-effort and reliable publishers
      qos_depth: 50                     # 0.2 s at 250 Hz
      diagnostics_period: 1.0
      markers_period: 0.05              # [s] of sample time: 20 Hz for RViz
      marker_frame: base_link
      marker_force_scale: 0.01          # 1 cm per N of f_t,max
      marker_torque_scale: 1.0          # 1 cm per 10 mN m of m_n,max
      log_throttle: 5.0
    egm_bridge:                         # irc5_egm_bridge
      bind_address: 127.0.0.1           # 0.0.0.0 to hear a controller on another machine
      port: 6510
      allowed_sender: ''                # the controller's address in production
      joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
      stamping: robot_clock
      topic: joint_states
      qos_depth: 100                    # 0.4 s at 250 Hz
      joint_bound: 12.6                 # [rad], two turns, as monitor.joint_bound (IRB 140 axis 6: +-400 deg)
      receive_buffer: 0                 # [bytes]; 0 = net.core.rmem_default
      reorder_window: 16
      diagnostics_period: 1.0
      clock_window: 2.0
    replay:
      log: ''
      rate: 1.0
      resample_rate: 0.0                # [Hz]; 0 publishes the logged samples as they are
      loop: false
      publish_clock: false
      clock_start: 1.0                  # [s], as sim_cell.clock_start
      joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
      gripper_joint: gripper_finger_gap
      bag_topic: /joint_states
      qos_depth: 100
      ack_topic: slip_monitor/state       # the monitor's stamped per-sample output
      ack_lag: 0.02                     # = the model's estimation.delay
      ack_timeout: 0.05
      wait_for_subscribers: 0
      wait_timeout: 10.0
      linger: 1.0
      tick: 0.001                       # 1 ms timing jitter
    guard:
      joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
      gripper_joint: gripper_finger_gap
      finger_gap: 0.0457                # q7 [m], as monitor.finger_gap
      target: 0.5                       # as monitor.advice_target: half the friction limit
      max_probability: 0.0              # e.g. 1e-3 with a calibrated uncertainty section; 0 = target
      min_gap: 0.0264                   # [m] half the ball's 52.7 mm: squeezing harder crushes it
      retime: false
      # IRB 140 axis speeds (datasheet: 200, 200, 260, 360, 360, 450 deg/s) and a PG 70 finger speed.
      velocity_limits: [3.49, 3.49, 4.54, 6.28, 6.28, 7.85, 0.2]
      # Not in the datasheet: assumed values of the order the IRC5 reaches with AccSet 100.
      acceleration_limits: [15.0, 15.0, 20.0, 30.0, 30.0, 40.0, 2.0]
      grid_points: 500
      output_step: 0.01                 # [s] 100 Hz points, closer where the quintic would overshoot
      min_step: 0.001                   # [s]
      smoothing: 0.02                   # [s]
      polygon_sides: 16                 # inscribed 16-gons: Q_i >= 0.96 target is where they bite first
      forecast_horizon: 0.3             # [s]
      gripper_speed: 0.05               # [m/s]
      tracking_tolerance: 0.01          # [rad] (0.6 deg)
      reactive_topic: /slip_monitor/state
      qos_depth: 50
      # ~/follow_joint_trajectory (doc/follow_joint_trajectory.md): MoveIt sends its goals here.
      controller_action: ""               # e.g. /arm_controller/follow_joint_trajectory; "" serves no action
      on_unsafe: retime
      max_slowdown: 3.0                 # MoveIt: allowed_execution_duration_scaling >= this
      controller_wait: 2.0              # [s]
    demo:
      # The IRC5 streams at 250 Hz, but at ~4 ms per sample the monitor would
      # take a whole core; at 100 Hz it takes under half of one.
      resample_rate: 100.0
      delay_intervals: 3.0              # 30 ms at 100 Hz (> 0.7 / online_cutoff = 14 ms)
      window_span: 0.3                  # [s]: 32 samples (the parameter file's window) cover 0.32 s
    cell:
      # The MuJoCo physics cell (slip_monitor.sim): the palm follows the arm's
      # flange pose, two force-driven pads squeeze the ball with F_ob(q7).
      timestep: 0.0005                  # [s]
      palm_mass: 1.4                    # [kg], about a Schunk PG 70
      palm_inertia: 0.002               # [kg m^2]
      pad_mass: 0.05                    # [kg] each
      pad_half_size: 0.015              # [m]
      pad_half_thickness: 0.003         # [m]
      tracking_frequency: 80.0          # [Hz] palm pose PD around the feed-forward (omega h = 0.25)
      tracking_damping: 1.0
      # MuJoCo's own contact law is not F_ob: the pads push with F_ob, the
      # contact only has to hold. A stiff one loses a sliding ball within
      # ~10 um (sliding pushes the surfaces apart); 15 ms holds for mm.
      contact_timeconst: 0.015          # [s]
      contact_dampratio: 1.0
      contact_impedance: 0.95
      impratio: 100.0                   # with the no-slip solver: no creep under gravity
      noslip_iterations: 50
      noslip_tolerance: 1.0e-15
      # Force-controlled grip on a rigid object: the pads' faces give 0.2 mm at 20 N,
      # so the finger gap sits just inside the object's width (the model sees it held).
      pad_compliance: 1.0e-5            # [m/N]
      min_gap: 0.0                      # [m] the PG 70's stroke
      max_gap: 0.068
      gripper_speed: 0.05               # [m/s] of the finger gap
      gripper_force: 200.0              # [N] per pad, the PG 70's largest grip force
      settle_time: 0.3                  # [s]
      # Held still, the ball creeps < 1e-9 m/s; turning loads make it creep up to
      # ~4e-5 m/s at Q_i ~ 0.25 (a 1 Hz twist of joint 6). A slide passes 1e-4 m/s
      # within a few ms of Q_i >= 1 and is dated from where it left 1e-5 m/s
      # (~0.5 ms after the onset on the vertical sine).
      slide_speed: 1.0e-4               # [m/s] slip speed at a contact that counts as sliding
      onset_speed: 1.0e-5               # [m/s] creep level a slide is dated from
    grip_controller:
      # grip_controller_node: the monitor's ~/grip_advice in, a finger-gap command out.
      nominal_gap: 0.04765              # [m] Table 5.1's gap for experiments 6-9
      min_gap: 0.035                    # [m]
      max_gap: 0.068                    # [m] the PG 70's stroke
      max_force: 20.0                   # [N] of F_ob: a soft ball, not the gripper's 200 N
      speed: 0.05                       # [m/s] the PG 70 closes about this fast
      close_margin: 0.0005              # [m] past the advised gap
      open_hysteresis: 0.0005           # [m]
      # Force mode (a force-controlled gripper: gripper.grip_force.source is not
      # polynomial): the advice is a force, the command a force, held and eased by
      # the same rules; nominal = gripper.grip_force.force, limit = its max_force.
      force_margin: 1.0                 # [N] beyond the advised force
      force_hysteresis: 1.0             # [N]
      force_rate: 200.0                 # [N/s] a Franka Hand's force builds in about 0.1 s
      hold_time: 1.0                    # [s] a motion's next peak usually comes within a second
      advice_timeout: 0.2               # [s] 10 advice periods of the monitor
      period: 0.01                      # [s]
      gripper_joint: gripper_finger_gap
    sim_cell:
      # sim_cell_node: the cell played in time, as a robot driver would.
      joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
      gripper_joint: gripper_finger_gap
      initial_joints_deg: [0.0, 0.0, 0.0, 0.0, 0.0, -26.0]   # level gripper (q6 reads -26 deg at its zero)
      initial_gap: 0.04765              # [m]
      rate: 1.0
      publish_rate: 250.0               # [Hz] as EGM
      publish_clock: true
      clock_start: 1.0                  # [s]
      tick: 0.002                       # [s] wall
    fleet:
      # slip-monitor fleet / fleet-report (slip_monitor/fleet/settings.py).
      warn_quality: 0.8                 # as monitor.warn_quality
      max_samples: 1000000              # model grid points peak at ~1.8 kB each: ~1.8 GB a worker; 1000 s at 1 ms steps
      logs_per_task: 16                 # short logs take ~10 ms of CPU each: a task's Dask and part-file cost spread over 16
      top_logs: 10
      histogram_step: 0.1
      histogram_top: 2.0
