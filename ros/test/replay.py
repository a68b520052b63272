#!/usr/bin/python3
"""Replays a recorded episode (npz obs/<input>) into hydra_rt_node and checks
what it publishes (scripts/ros_test.sh runs it; it needs a rosmaster and the
node running).

  replay.py exact EPISODE.npz EVENTS.jsonl CONFIG.json [BLOB SCENE TIMEOUT MODULE_DIR]
      The node runs with ~tick_on:=complete_set. Sends tick t's observation
      set (stamps 1000 + 0.1 t), waits for the tick's command/twist,
      command/gripper and diagnostics, then sends the next one at most at
      10 Hz. The camera frames go as rgb8, bgr8, rgba8 (padded rows) and
      bgra8 in turn. Before some ticks it sends an extra bad set (an old
      camera stamp, a NaN pose, mono8, a wrong size, an unknown encoding,
      data shorter than height * step) that must hold with its reason. The
      committed ticks' commands must equal EVENTS.jsonl's (`hydra-rt run
      --events`): the same %.9g text, and float32 values for dense ticks.
      With BLOB ...: also the float64 bits of a replay through the hydra_rt
      Python module in MODULE_DIR (Policy.step + ModeMachine.tick on the
      episode, control time 0.1 s per tick), for the waypoint ticks too.
  replay.py stop EPISODE.npz CONFIG.json MAX_AGE
      The node runs on its 10 Hz timer (ROS time). Publishes every input at
      30 Hz stamped now, stops the first camera's publisher after 2 s and
      goes on with the others: the first tick whose clock is past the
      camera's last stamp + MAX_AGE must hold (stale, naming the camera),
      and every later one.
Prints one line of results (`exact: ...` / `stop: ...`); exit 1 on a failure."""
import json
import math
import re
import sys
import threading
import time

import numpy as np
import rospy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from sensor_msgs.msg import Image, JointState

POSE = ("ee_position", "ee_orientation")
ENCODINGS = ("rgb8", "bgr8", "rgba8", "bgra8")


def fail(msg):
    print("replay: FAIL: " + msg, flush=True)
    sys.exit(1)


class Episode:
    def __init__(self, npz, config_json):
        ep = np.load(npz)
        self.obs = {k[4:]: ep[k] for k in ep.files if k.startswith("obs/")}
        cfg = json.load(open(config_json))
        self.channels = {c["name"]: c.get("frame_channels", "rgb") for c in cfg["cameras"]}
        self.cameras = [c["name"] for c in cfg["cameras"]]
        self.joints = [d["name"] for d in cfg["low_dim"] if d["name"] not in POSE]
        self.ticks = len(self.obs[POSE[0]])

    def rgb(self, name, t):
        f = self.obs[name][t]
        return f if self.channels[name] == "rgb" else f[..., ::-1]


def image_msg(rgb, encoding, stamp, pad=0):
    """rgb (H, W, 3) uint8 as an Image in `encoding`, rows padded by `pad` bytes."""
    h, w, _ = rgb.shape
    if encoding == "rgb8":
        px = rgb
    elif encoding == "bgr8":
        px = rgb[..., ::-1]
    elif encoding in ("rgba8", "bgra8"):
        alpha = np.full((h, w, 1), 77, np.uint8)
        px = np.concatenate([rgb if encoding == "rgba8" else rgb[..., ::-1], alpha], axis=2)
    elif encoding == "mono8":
        px = rgb[..., :1]
    else:  # an encoding the runtime does not know: 3 bytes a pixel
        px = rgb
    rows = np.ascontiguousarray(px).reshape(h, -1)
    if pad:
        rows = np.concatenate([rows, np.zeros((h, pad), np.uint8)], axis=1)
    m = Image()
    m.header.stamp = stamp
    m.height, m.width, m.encoding = h, w, encoding
    m.step = rows.shape[1]
    m.data = rows.tobytes()
    return m


class Io:
    def __init__(self, ep):
        self.ep = ep
        self.pubs = {n: rospy.Publisher(n, Image, queue_size=100) for n in ep.cameras}
        self.pubs["ee_pose"] = rospy.Publisher("ee_pose", PoseStamped, queue_size=100)
        for n in ep.joints:
            self.pubs[n] = rospy.Publisher(n, JointState, queue_size=100)
        self.lock = threading.Condition()
        self.twists, self.grippers, self.diags = {}, {}, []
        self.subs = [rospy.Subscriber("command/twist", TwistStamped, self.on_twist),
                     rospy.Subscriber("command/gripper", JointState, self.on_gripper),
                     rospy.Subscriber("diagnostics", DiagnosticArray, self.on_diag)]

    def on_twist(self, m):
        with self.lock:
            self.twists[m.header.stamp] = m
            self.lock.notify_all()

    def on_gripper(self, m):
        with self.lock:
            self.grippers[m.header.stamp] = m
            self.lock.notify_all()

    def on_diag(self, m):
        values = {kv.key: kv.value for kv in m.status[0].values}
        values["message"] = m.status[0].message
        with self.lock:
            self.diags.append((m.header.stamp, values))
            self.lock.notify_all()

    def wait_connected(self, timeout=30.0):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if all(p.get_num_connections() > 0 for p in self.pubs.values()) and \
                    all(s.get_num_connections() > 0 for s in self.subs):
                return
            time.sleep(0.05)
        fail("the node did not connect to the replayer's topics within %g s" % timeout)

    def wait_tick(self, count, timeout=20.0):
        """The diagnostics number `count` (0-based) and its twist and gripper."""
        end = time.monotonic() + timeout
        with self.lock:
            while True:
                if len(self.diags) > count:
                    stamp, values = self.diags[count]
                    if stamp in self.twists and stamp in self.grippers:
                        return values, self.twists[stamp], self.grippers[stamp]
                left = end - time.monotonic()
                if left <= 0:
                    fail("no tick %d from the node within %g s" % (count, timeout))
                self.lock.wait(left)

    def send(self, t, stamp, encoding="rgb8", bad=None):
        """Tick t's observation set stamped `stamp`; camera i in the encoding after
        `encoding` by i (rgba8 with 8 padding bytes a row); `bad` spoils it."""
        ep = self.ep
        s = rospy.Time.from_sec(stamp)
        for i, n in enumerate(ep.cameras):
            cam_stamp, enc, rgb = s, ENCODINGS[(ENCODINGS.index(encoding) + i) % 4], ep.rgb(n, t)
            if i == 0 and bad == "stale_camera":
                cam_stamp = rospy.Time.from_sec(stamp - 0.3)
            if i == 0 and bad == "mono8":
                enc = "mono8"
            if i == 0 and bad == "wrong_size":
                rgb = np.ascontiguousarray(rgb[::2, ::2])
            if i == 0 and bad == "unknown_encoding":
                enc = "yuv422"
            msg = image_msg(rgb, enc, cam_stamp, pad=8 if enc == "rgba8" else 0)
            if i == 0 and bad == "short_data":
                msg.data = msg.data[:len(msg.data) // 2]
            self.pubs[n].publish(msg)
        pose = PoseStamped()
        pose.header.stamp = s
        pos = [float(v) for v in ep.obs[POSE[0]][t]]
        quat = [float(v) for v in ep.obs[POSE[1]][t]]
        if bad == "nan_pose":
            pos[0] = math.nan
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = pos
        (pose.pose.orientation.x, pose.pose.orientation.y, pose.pose.orientation.z,
         pose.pose.orientation.w) = quat
        self.pubs["ee_pose"].publish(pose)
        for n in ep.joints:
            js = JointState()
            js.header.stamp = s
            js.name = [n]
            js.position = [float(v) for v in ep.obs[n][t]]
            self.pubs[n].publish(js)


def command_of(twist, gripper):
    v = twist.twist
    return [v.linear.x, v.linear.y, v.linear.z, v.angular.x, v.angular.y, v.angular.z,
            *gripper.position]


# Before these ticks an extra bad set, and the hold it must give.
BAD = {3: ("stale_camera", "stale"), 6: ("nan_pose", "invalid_input"),
       9: ("mono8", "invalid_input"), 12: ("wrong_size", "invalid_input"),
       15: ("unknown_encoding", "invalid_input"), 18: ("short_data", "invalid_input")}


def binding_replay(ep, blob, scene, timeout, module_dir):
    """Each tick's command (float64) from hydra_rt.Policy + ModeMachine, as --events replays."""
    sys.path.insert(0, module_dir)
    import hydra_rt
    policy = hydra_rt.Policy(blob)
    checker = hydra_rt.SegmentChecker(hydra_rt.Scene.load(scene), margin=0.0)
    machine = hydra_rt.ModeMachine(timeout_s=timeout, checker=checker)
    control_time, commands = 0.0, []
    for t in range(ep.ticks):
        out = policy.step({k: v[t] for k, v in ep.obs.items()})
        pose = np.concatenate([ep.obs[POSE[0]][t], ep.obs[POSE[1]][t]]).astype(np.float64)
        commands.append(np.asarray(machine.tick(out, pose, control_time)["action"], np.float64))
        control_time += 0.1
    return commands


def exact(npz, events_path, config_json, blob=None, scene=None, timeout=None, module_dir=None):
    ep = Episode(npz, config_json)
    reference = binding_replay(ep, blob, scene, float(timeout), module_dir) if blob else None
    want = []
    for line in open(events_path):
        m = re.search(r'"command": \[([^\]]*)\]', line)
        executed = re.search(r'"executed": "(\w+)"', line).group(1)
        want.append(([x.strip() for x in m.group(1).split(",")], executed))
    if len(want) != ep.ticks:
        fail("%s has %d lines for %d ticks" % (events_path, len(want), ep.ticks))
    io = Io(ep)
    io.wait_connected()
    count, sets, last_gripper = 0, 0, None
    sources, stale_after = {}, None
    next_send = time.monotonic()
    for t in range(ep.ticks):
        todo = []
        if t in BAD:
            todo.append((1000.0 + 0.1 * t - 0.05, BAD[t]))
        todo.append((1000.0 + 0.1 * t, None))
        for stamp, bad in todo:
            time.sleep(max(0.0, next_send - time.monotonic()))  # at most 10 Hz
            next_send = time.monotonic() + 0.1
            io.send(t, stamp, encoding=ENCODINGS[t % 4], bad=bad[0] if bad else None)
            sets += 1
            values, twist, gripper = io.wait_tick(count)
            count += 1
            got = command_of(twist, gripper)
            if bad:
                if values["hold"] != bad[1]:
                    fail("tick %d, bad set %s: hold %r (%s), want %s" %
                         (t, bad[0], values["hold"], values["message"], bad[1]))
                if got[:6] != [0.0] * 6 or list(gripper.position) != last_gripper:
                    fail("tick %d, bad set %s: the hold sent %r" % (t, bad[0], got))
                if bad[0] == "stale_camera":
                    if "'%s'" % ep.cameras[0] not in values["hold_detail"]:
                        fail("stale hold does not name %s: %s" % (ep.cameras[0], values["hold_detail"]))
                continue
            if values["hold"] != "none":
                fail("tick %d held: %s" % (t, values["message"]))
            if int(values["tick"]) != t:
                fail("tick %d: the node committed its tick %s" % (t, values["tick"]))
            text = ["%.9g" % v for v in got]
            if text != want[t][0] or values["source"] != want[t][1]:
                fail("tick %d: node %s %s, hydra-rt run --events %s %s" %
                     (t, values["source"], text, want[t][1], want[t][0]))
            if reference is not None and np.float64(got).tobytes() != reference[t].tobytes():
                fail("tick %d: node %r, the binding's replay %r (float64 bits)" %
                     (t, got, reference[t].tolist()))
            if values["source"] == "dense" and any(float(np.float32(v)) != v for v in got):
                fail("tick %d: a dense command that is not float32: %r" % (t, got))
            sources[values["source"]] = sources.get(values["source"], 0) + 1
            last_gripper = list(gripper.position)
        if t in BAD and BAD[t][0] == "stale_camera":
            stale_after = 1  # the tick of the set with the old stamp held (checked above)
    kinds = ", ".join("%d %s" % (n, s) for s, n in sorted(sources.items()))
    print("exact: %d committed ticks equal to hydra-rt run --events (%s; %%.9g text, float32 for "
          "dense)%s, %d bad sets held with their reason (%s); %d sets sent" %
          (ep.ticks, kinds, "" if reference is None else
           " and to the float64 bits of the hydra_rt module's Policy + ModeMachine replay",
           len(BAD), ", ".join("%s: %s" % b for b in BAD.values()), sets))
    print("summary: %d ticks bitwise equal to hydra-rt run, stale camera HOLD after %d tick" %
          (ep.ticks, stale_after), flush=True)


def stop(npz, config_json, max_age):
    ep = Episode(npz, config_json)
    io = Io(ep)
    io.wait_connected()
    camera = ep.cameras[0]
    start = time.monotonic()
    stopped_at, last_stamp, t = None, None, 0
    while time.monotonic() - start < 3.5:
        now = rospy.Time.now()
        if stopped_at is None and time.monotonic() - start >= 2.0:
            io.pubs[camera].unregister()  # the camera's publisher stops
            del io.pubs[camera]
            ep.cameras = ep.cameras[1:]
            stopped_at = now.to_sec()
        if stopped_at is None:
            last_stamp = now.to_sec()
        io.send(t % ep.ticks, now.to_sec())
        t += 1
        time.sleep(1 / 30)
    with io.lock:
        diags = [(s.to_sec(), v) for s, v in io.diags]
    before = [v for s, v in diags if float(v["start_s"]) <= last_stamp]
    after = [v for s, v in diags if float(v["start_s"]) > last_stamp + max_age]
    committed = sum(v["hold"] == "none" for v in before)
    if committed == 0:
        fail("no committed tick before the camera stopped (%d ticks: %s)" %
             (len(before), sorted({v["message"] for v in before})))
    if not after:
        fail("no tick past the camera's last stamp + %g s" % max_age)
    first = next((i for i, v in enumerate(after)
                  if v["hold"] == "stale" and "'%s'" % camera in v["hold_detail"]), None)
    if first is None:
        fail("no stale hold naming %s after it stopped: %s" % (camera, [v["message"] for v in after][:3]))
    if first != 0:
        fail("the first tick past the camera's last stamp + %g s did not hold: %s" %
             (max_age, after[0]["message"]))
    bad = [v["message"] for v in after[first:]
           if v["hold"] != "stale" or "'%s'" % camera not in v["hold_detail"]]
    if bad:
        fail("ticks after the first stale hold that did not hold stale on %s: %s" % (camera, bad[:3]))
    between = sum(last_stamp < float(v["start_s"]) <= last_stamp + max_age for _, v in diags)
    print("stop: %d ticks (%d committed) before %s stopped; %d ticks within max_age %g s of its last "
          "stamp; the first tick past it %s; %d later ticks all held stale" %
          (len(before), committed, camera, between, max_age,
           "held" if first == 0 else "committed", len(after) - first))
    print("summary: stopped publisher HOLD after %d tick" % (first + 1), flush=True)


if __name__ == "__main__":
    rospy.init_node("hydra_replay", anonymous=True, disable_signals=True)
    if len(sys.argv) in (5, 9) and sys.argv[1] == "exact":
        exact(*sys.argv[2:])
    elif len(sys.argv) == 5 and sys.argv[1] == "stop":
        stop(sys.argv[2], sys.argv[3], float(sys.argv[4]))
    else:
        sys.exit(__doc__)
    rospy.signal_shutdown("done")
