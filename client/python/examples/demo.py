#!/usr/bin/python3
"""Creates a room, pushes targets of several forms, prints frames.

    client/python/examples/demo.py --server 127.0.0.1:50051 [--frames 120]

Needs a running rotsyncd (./scripts/run starts one on 127.0.0.1:50051) and
the generated stubs (client/python/generate-stubs, or ROTSYNC_PYTHON_STUBS).
Stops by itself after --frames frames, or when every object has arrived.
"""
import argparse
import math
import os
import sys
import uuid

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
from rotsync_client import Client, Target  # noqa: E402


def same_rotation(a, b):
    """q and -q are the same rotation; frames carry single precision."""
    return abs(sum(x * y for x, y in zip(a, b))) > 1 - 1e-6


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--server", default="127.0.0.1:50051", help="rotsyncd's HOST:PORT")
    parser.add_argument("--room", default="", help="room id (default: a new, unique one)")
    parser.add_argument("--frames", type=int, default=120, help="frames to print at most")
    args = parser.parse_args()
    room = args.room or f"demo-{uuid.uuid4().hex[:8]}"

    with Client(args.server) as c:
        c.wait_ready(timeout=10)
        info = c.create_room(room, tick_hz=30)
        print(f"room {info.room_id} at {info.tick_hz:g} Hz")
        c.create_object(room, "turret", max_speed=math.radians(180))
        c.create_object(room, "camera", max_speed=math.radians(90), position=(0, 2, 0))
        with c.subscribe(room, euler_sequence="YXZ") as frames:
            # What each target resolves to, to see in the frames when it is
            # reached (the frames, not a GetObject, which would show the
            # present while this loop may still print the past).
            goals = {
                "turret": c.set_target(room, "turret", Target.euler("YXZ", 90, 0, 0, degrees=True)),
                "camera": c.set_target(room, "camera", Target.look_at_point((5, 0, 5))),
            }
            arrived = set()
            for n, frame in enumerate(frames):
                if n >= args.frames:
                    break
                for object_id, state in sorted(frame.objects.items()):
                    x, y, z, w = state.orientation
                    yaw, pitch, roll = state.euler.angles
                    print(f"tick {frame.tick:5d} {frame.kind:9s} {object_id:7s} "
                          f"q=({x:+.4f}, {y:+.4f}, {z:+.4f}, {w:+.4f}) "
                          f"YXZ=({yaw:+7.2f}, {pitch:+7.2f}, {roll:+7.2f}) deg")
                    if same_rotation(state.orientation, goals[object_id]):
                        arrived.add(object_id)
                if len(arrived) == 2:
                    print("both arrived")
                    break
        c.delete_room(room)


if __name__ == "__main__":
    main()
