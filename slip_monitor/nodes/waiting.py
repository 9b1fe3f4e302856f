"""Waiting inside an action's execute coroutine without blocking the node's executor."""

from rclpy.clock import Clock, ClockType
from rclpy.task import Future


async def sleep(node, seconds):
    """Resume after `seconds` of steady (wall) time; the executor serves the node's other callbacks meanwhile."""
    done = Future()
    timer = node.create_timer(seconds, lambda: done.done() or done.set_result(None),
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
    try:
        await done
    finally:
        node.destroy_timer(timer)
