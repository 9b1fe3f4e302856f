# Default settings of slip_monitor_node (monitor), slip_replay_node (replay),
# slip_guard_node and slip-monitor check-plan (guard), and slip-monitor demo
# (demo); the model's parameters are in irb140_pg70_ball.yaml. Each node reads these first, then the files given
# with --ros-args --params-file, then -p overrides. Descriptions and allowed
# ranges: slip_monitor/settings.py and the README's "ROS interface".
/**:
  ros__parameters:
    monitor:
      joint_names: [joint_1, joint_2, joint_3, joint_4, joint_5, joint_6]
      gripper_joint: gripper_finger_gap
      finger_gap: 0.0457                # q7 [m]: Table 5.1's most common gap
      warn_quality: 0.8
      advice_target: 0.5                # half the friction limit, as a margin
      advice_period: 0.02               # [s] of sample time: 50 Hz is plenty for a gripper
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
    demo:
      # The IRC5 streams at 250 Hz, but at ~4 ms per sample the monitor would
      # take a whole core; at 100 Hz it takes under half of one.
      resample_rate: 100.0
      delay_intervals: 3.0              # 30 ms at 100 Hz (> 0.7 / online_cutoff = 14 ms)
      window_span: 0.3                  # [s]: 32 samples (the parameter file's window) cover 0.32 s
