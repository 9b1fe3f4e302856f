"""slip_monitor: slip prediction for two-finger grasps from joint motion."""
