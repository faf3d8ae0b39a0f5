"""The suite's QoS profiles, one place for every node.

LATCHED: plans and results (transient local, the last one kept for late
joiners); SUMMARIES: plan summaries (transient local, a short history so a
late joiner also gets the summary of the latched plan when failed requests
came after it); INPUT: what a node must not miss of those while it is busy
(keep all: DDS queues every plan until the node takes it, where a
keep-last queue would overwrite plans silently); STREAM: per-sample streams
(keep all, reliable: a publisher whose subscribers fall behind waits for
them instead of overwriting what they have not received). ROS layer, for
the nodes: the library modules import no rclpy."""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
SUMMARIES = QoSProfile(depth=20, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_LAST)
INPUT = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.TRANSIENT_LOCAL, history=HistoryPolicy.KEEP_ALL)
STREAM = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_ALL)
# COMMAND: trajectories into a controller (what a joint_trajectory_controller
# subscribes with: reliable, volatile, so a late controller never runs an old
# plan); STATE: joint states and other sensor-like state at a fixed rate.
COMMAND = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
STATE = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                   durability=DurabilityPolicy.VOLATILE, history=HistoryPolicy.KEEP_LAST)
