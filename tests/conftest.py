"""Shared fixtures: a private rclpy Context on its own ROS domain (parallel test processes never see each other)."""
import pytest


@pytest.fixture
def ros_context():
    """An initialised rclpy Context on a fresh domain id; shut down after the test."""
    import rclpy
    from rclpy.context import Context

    from .ros_support import next_domain_id

    c = Context()
    rclpy.init(context=c, domain_id=next_domain_id())
    yield c
    c.try_shutdown()
