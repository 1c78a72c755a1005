#!/usr/bin/env python3
"""A ROS 2 bag (sqlite3 storage, .db3) to calmride's trajectory CSV (t,x,y,v,heading).

Two kinds of topic, decoded from their CDR bytes with the standard library only:
  nav_msgs/msg/Odometry                       one row a message: t from the header
                                              stamp, speed |twist.linear.x, y|;
  autoware_auto_planning_msgs/msg/Trajectory  (or autoware_planning_msgs) the points
                                              of one message (--message, default the
                                              last): t = time_from_start, v =
                                              longitudinal_velocity_mps.
Heading is the pose's yaw. Usage:
  rosbag_to_csv.py BAG.db3 --topic /localization/kinematic_state > drive.csv
  calmride track --trajectory drive.csv --scenario ROAD --out DIR
MCAP bags: convert to sqlite3 first (ros2 bag convert).
"""
import argparse
import math
import os
import sqlite3
import struct
import sys
import urllib.parse


class Cdr:
    """Little- or big-endian CDR after the 4-byte encapsulation header; alignment from its end."""

    def __init__(self, data):
        self.data, self.at = data, 4
        self.order = "<" if data[1] & 1 else ">"

    def _take(self, fmt, size):
        self.at += (-(self.at - 4)) % size
        value = struct.unpack_from(self.order + fmt, self.data, self.at)[0]
        self.at += size
        return value

    def u32(self): return self._take("I", 4)
    def i32(self): return self._take("i", 4)
    def f32(self): return self._take("f", 4)
    def f64(self): return self._take("d", 8)

    def string(self):
        n = self.u32()
        text = self.data[self.at:self.at + n - 1].decode("utf-8", "replace")
        self.at += n
        return text

    def stamp(self): return self.i32() + 1e-9 * self.u32()

    def pose(self):  # geometry_msgs/Pose: position, orientation (x, y, z, w) -> x, y, yaw
        x, y, _ = self.f64(), self.f64(), self.f64()
        qx, qy, qz, qw = self.f64(), self.f64(), self.f64(), self.f64()
        return x, y, math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def odometry_row(data):
    c = Cdr(data)
    t = c.stamp()
    c.string(), c.string()  # header frame_id, child_frame_id
    x, y, yaw = c.pose()
    for _ in range(36): c.f64()  # pose covariance
    vx, vy = c.f64(), c.f64()
    return t, x, y, math.hypot(vx, vy), yaw


def trajectory_rows(data):
    c = Cdr(data)
    c.stamp(), c.string()
    rows = []
    for _ in range(c.u32()):
        t = c.stamp()
        x, y, yaw = c.pose()
        v = c.f32()
        for _ in range(5): c.f32()  # lateral velocity, acceleration, heading rate, wheel angles
        rows.append((t, x, y, abs(v), yaw))
    return rows


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("bag", help="the bag's .db3 file")
    p.add_argument("--topic", required=True)
    p.add_argument("--message", type=int, default=-1, help="Trajectory topics: which message (default: the last)")
    a = p.parse_args()
    if not os.path.isfile(a.bag):
        sys.exit(f"{a.bag}: no such file")
    # Read-only, the path quoted: '#' or '?' in it must not end the file name (sqlite would create it).
    uri = "file:" + urllib.parse.quote(os.path.abspath(a.bag)) + "?mode=ro"
    try:
        db = sqlite3.connect(uri, uri=True)
        found = db.execute("SELECT id, type FROM topics WHERE name = ?", (a.topic,)).fetchone()
    except sqlite3.Error as e:
        sys.exit(f"{a.bag}: not a ROS 2 bag's database ({e})")
    if not found:
        names = ", ".join(n for (n,) in db.execute("SELECT name FROM topics"))
        sys.exit(f"{a.bag}: no topic {a.topic} (topics: {names})")
    topic, kind = found
    blobs = [d for (d,) in db.execute("SELECT data FROM messages WHERE topic_id = ? ORDER BY timestamp", (topic,))]
    try:
        if kind == "nav_msgs/msg/Odometry":
            rows = [odometry_row(d) for d in blobs]
        elif kind.endswith("planning_msgs/msg/Trajectory"):
            if not blobs or not -len(blobs) <= a.message < len(blobs):
                sys.exit(f"{a.bag}: topic {a.topic} has {len(blobs)} messages, no message {a.message}")
            rows = trajectory_rows(blobs[a.message])
        else:
            sys.exit(f"{a.bag}: topic {a.topic} is {kind}; expected nav_msgs/msg/Odometry or a planning Trajectory")
    except (struct.error, IndexError, TypeError, ValueError, UnicodeDecodeError) as e:
        sys.exit(f"{a.bag}: topic {a.topic}: a message is not valid CDR of {kind} ({type(e).__name__}: {e})")
    print("t,x,y,v,heading")
    for r in rows:
        print(",".join(repr(float(v)) for v in r))


if __name__ == "__main__":
    main()
