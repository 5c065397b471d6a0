#!/usr/bin/python3
"""Prints an object's interpolated orientation at 144 Hz from 20 Hz frames.

    client/python/examples/interpolate.py [--server 127.0.0.1:50051]
        [--room ROOM] [--object ID] [--seconds 3] [--hz 144]
        [--encoding proto|compact|segments]

Subscribes to ROOM with frame_interval_ticks=3 (20 frames a second at
60 Hz), feeds every frame to an InterpolatedRoom and prints, --hz times a
second for --seconds, the object's orientation 100 ms (two frame
intervals) in the past, slerped between the frames around that time, and
the status (interpolated, held). With --encoding segments the frames
carry motions instead (every tick, but only when a motion changes: a
steady turn is sent once), and the view evaluates the object's motion
exactly at the render tick, 2 ticks (33 ms at 60 Hz) in the past.
Without --room, or when ROOM does not
exist, it makes the room with an object "spinner" turning about +Y at
1 rad/s, and deletes it at the end. Needs a running rotsyncd
(./scripts/run starts one on 127.0.0.1:50051) and the generated stubs
(client/python/generate-stubs, or ROTSYNC_PYTHON_STUBS).
"""
import argparse
import math
import os
import sys
import time
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from rotsync_client import Client, InterpolatedRoom, NotFoundError, Target  # noqa: E402

SPEED = 1.0  # rad/s, the spinner's
LEAD = 1.0   # rad: its target stays this far ahead, less than pi (the short way)


def yaw_deg(q):
    """The yaw (about +Y, intrinsic YXZ's first angle) of (x, y, z, w), in degrees."""
    x, y, z, w = q
    return math.degrees(math.atan2(2 * (x * z + w * y), 1 - 2 * (x * x + y * y)))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051", help="rotsyncd's HOST:PORT")
    parser.add_argument("--room", default="", help="room id (default: a new one, with a spinner)")
    parser.add_argument("--object", default="", help="object id (default: the first by id)")
    parser.add_argument("--seconds", type=float, default=3.0, help="how long to print")
    parser.add_argument("--hz", type=float, default=144.0, help="render rate")
    parser.add_argument("--encoding", choices=("proto", "compact", "segments"),
                        default="proto", help="frame encoding (default proto)")
    args = parser.parse_args()
    room = args.room or f"interp-{uuid.uuid4().hex[:8]}"
    segments = args.encoding == "segments"

    with Client(args.server) as c:
        c.wait_ready(timeout=10)
        try:
            tick_hz = c.get_room(room).tick_hz
            spinner = None
        except NotFoundError:
            tick_hz = c.create_room(room, tick_hz=60).tick_hz
            c.create_object(room, "spinner", max_speed=SPEED)
            spinner = "spinner"
        # SEGMENTS: the tick rate maps render times to ticks from the first
        # frame on; frames only when a motion changes (interval 1).
        view = InterpolatedRoom(tick_hz=tick_hz if segments else None)
        frames_read = 0
        with c.subscribe(room, frame_interval_ticks=1 if segments else 3,
                         encoding=args.encoding) as frames:
            period_ns = round(1e9 / args.hz)
            start = time.monotonic_ns()
            steered = None
            for i in range(round(args.seconds * args.hz)):
                # Take in what arrived; the view stamps each with time.time_ns().
                while True:
                    try:
                        frame = frames.next_frame(timeout=0)
                    except TimeoutError:
                        break
                    if frame is None:
                        sys.exit("the stream ended")
                    view.add_frame(frame)
                    frames_read += 1
                now = time.monotonic_ns()
                if spinner and (steered is None or now - steered >= 500_000_000):
                    angle = SPEED * (now - start) / 1e9 + LEAD
                    c.set_target(room, spinner, Target.axis_angle((0, 1, 0), angle))
                    steered = now
                sample = view.sample()
                object_id = args.object or min(sample.orientations, default="")
                q = sample.orientations.get(object_id)
                if q is None:
                    print(f"{(now - start) / 1e9:7.4f} s  {sample.status:12s}  (no object yet)")
                else:
                    print(f"{(now - start) / 1e9:7.4f} s  {sample.statuses[object_id]:12s}  "
                          f"{object_id}  yaw {yaw_deg(q):+8.3f} deg  "
                          f"q=({q[0]:+.5f}, {q[1]:+.5f}, {q[2]:+.5f}, {q[3]:+.5f})  "
                          f"frames {frames_read}")
                # The next render time (a display's vsync, in a game).
                wait = start + (i + 1) * period_ns - time.monotonic_ns()
                if wait > 0:
                    time.sleep(wait / 1e9)
        offset = view.clock_offset_ns
        print(f"{i + 1} renders from {frames_read} frames; delay {view.delay_ns / 1e6:.1f} ms, "
              f"clock offset {offset / 1e6 if offset is not None else float('nan'):.3f} ms")
        if spinner:
            c.delete_room(room)


if __name__ == "__main__":
    main()
