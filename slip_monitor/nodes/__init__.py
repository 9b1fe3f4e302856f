"""rclpy nodes: thin wrappers that convert with msg_bridge, call the model, publish."""
