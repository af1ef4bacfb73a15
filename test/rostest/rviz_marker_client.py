"""What the VR-mode rostests share: playing rviz on the VrController nodelet's interactive marker
server (the feedback messages rviz sends, with the fields it fills), watching the stations (the
server's markers, both avatar arms' states and stops, the avatar world's objects), and waiting
for a condition on that state, which the subscribers keep under a lock."""
import math

import rospy
from avatar_telemanip.msg import AvatarFeedback
from geometry_msgs.msg import Point, Pose, PoseArray
from visualization_msgs.msg import InteractiveMarkerFeedback, InteractiveMarkerInit

SERVER = "/operator/vr_controller"
CLIENT_ID = "/rviz/InteractiveMarkers"
MENU_TOGGLE_ENTRY = 1  # the first (only) menu entry: "open / close hand"


def rpy_to_quaternion(roll, pitch, yaw):
    """(w, x, y, z) of the URDF fixed-axis roll-pitch-yaw R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (cr * cp * cy + sr * sp * sy,   # w
            sr * cp * cy - cr * sp * sy,   # x
            cr * sp * cy + sr * cp * sy,   # y
            cr * cp * sy - sr * sp * cy)   # z


def pose(position, rpy):
    """A geometry_msgs/Pose from a position [m] and roll-pitch-yaw [rad]."""
    p = Pose()
    p.position.x, p.position.y, p.position.z = position
    p.orientation.w, p.orientation.x, p.orientation.y, p.orientation.z = rpy_to_quaternion(*rpy)
    return p


def feedback(marker, event, marker_pose, control="drag", menu_entry=0):
    """The InteractiveMarkerFeedback rviz sends for `marker` (from <server>/update_full)."""
    f = InteractiveMarkerFeedback()
    f.header.frame_id = marker.header.frame_id
    f.header.stamp = rospy.Time.now()
    f.client_id = CLIENT_ID
    f.marker_name = marker.name
    f.control_name = control
    f.event_type = event
    f.pose = marker_pose
    f.menu_entry_id = menu_entry
    f.mouse_point = Point(marker_pose.position.x, marker_pose.position.y, marker_pose.position.z)
    f.mouse_point_valid = event in (InteractiveMarkerFeedback.MOUSE_DOWN,
                                    InteractiveMarkerFeedback.MOUSE_UP,
                                    InteractiveMarkerFeedback.BUTTON_CLICK)
    return f


def wait_for(lock, predicate, timeout_s):
    """True once predicate() (called under lock) holds, False after timeout_s [s]."""
    deadline = rospy.get_time() + timeout_s
    while not rospy.is_shutdown() and rospy.get_time() < deadline:
        with lock:
            if predicate():
                return True
        rospy.sleep(0.1)
    return False


class StationWatch(object):
    """The marker server's markers by name, each avatar arm's last AvatarFeedback state and its
    transitions into STATE_STOPPED, and the avatar world's objects (/avatar/objects), kept under
    lock by their subscribers. on_stop(side, msg), if given, is called (under lock) at each stop."""

    def __init__(self, lock, on_stop=None):
        self.lock = lock
        self.on_stop = on_stop
        self.markers = {}
        self.states = {"left": None, "right": None}
        self.stops = {"left": 0, "right": 0}
        self.objects = None
        rospy.Subscriber(SERVER + "/update_full", InteractiveMarkerInit, self._on_init)
        for side in ("left", "right"):
            rospy.Subscriber("/avatar/%s/feedback" % side, AvatarFeedback, self._on_feedback,
                             callback_args=side, queue_size=10)
        rospy.Subscriber("/avatar/objects", PoseArray, self._on_objects, queue_size=2)

    def reset_stops(self):
        """Counts stops from now on (call under lock)."""
        self.stops = {"left": 0, "right": 0}

    def _on_init(self, msg):
        with self.lock:
            for m in msg.markers:
                self.markers[m.name] = m

    def _on_feedback(self, msg, side):
        with self.lock:
            if msg.state == AvatarFeedback.STATE_STOPPED and self.states[side] != msg.state:
                self.stops[side] += 1
                if self.on_stop is not None:
                    self.on_stop(side, msg)
            self.states[side] = msg.state

    def _on_objects(self, msg):
        with self.lock:
            self.objects = msg
