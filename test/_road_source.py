"""A test publisher of road/profile + road/info (latched), standing in for roughness_node."""
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2

from vload_ros.ros.conversions import profile_to_pointcloud2, road_info_msg

LATCHED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


class RoadSource:
    """Test publisher of road/profile + road/info (latched), like roughness_node."""

    def __init__(self, node, namespace=''):
        self.node = node
        self.cloud_pub = node.create_publisher(PointCloud2, f'{namespace}road/profile', LATCHED)
        self.info_pub = node.create_publisher(DiagnosticStatus, f'{namespace}road/info', LATCHED)

    def publish(self, profile, stamp_ns, max_points=5000):
        stamp = Time(sec=stamp_ns // 10 ** 9, nanosec=stamp_ns % 10 ** 9)
        chunks = profile_to_pointcloud2(profile.x, 0.0, profile.z, 'road', stamp, max_points)
        for c in chunks:
            self.cloud_pub.publish(c)
        self.info_pub.publish(road_info_msg(stamp, 'road', len(chunks), profile.z.size,
                                            profile.x[0], profile.x[-1]))
