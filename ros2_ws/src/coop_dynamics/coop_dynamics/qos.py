"""The suite's QoS profiles, one place for every node.

LATCHED: plans and results (transient local, the last one kept for late
joiners); SUMMARIES: plan summaries (transient local, a short history so a
late joiner also gets the summary of the latched plan when failed requests
came after it); STREAM: per-sample streams (volatile, deep enough for a
whole plan's burst). ROS layer, for the nodes: the library modules import no rclpy."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
SUMMARIES = QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
STREAM = QoSProfile(depth=2000, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
