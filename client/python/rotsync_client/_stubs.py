"""Finds the modules protoc generates from proto/ (rotsync/v1, grpc/health/v1).

The stubs are not checked in: they are generated from the .proto files by
protoc and grpc_python_plugin (the CMake build does it; so does
client/python/generate-stubs for a checkout without CMake). They are looked
for, in order, in the directory named by ROTSYNC_PYTHON_STUBS, in
rotsync_client/_generated (where generate-stubs writes by default), and on
sys.path.
"""
import importlib
import os
import sys

import grpc

_HERE = os.path.dirname(os.path.abspath(__file__))


def _add(directory):
    if directory and os.path.isdir(os.path.join(directory, "rotsync", "v1")):
        if directory not in sys.path:
            sys.path.insert(0, directory)
        # grpc is a regular package: extend its path so that the generated
        # grpc/health/v1 next to rotsync/v1 imports as grpc.health.v1.
        health = os.path.join(directory, "grpc")
        if os.path.isdir(health) and health not in grpc.__path__:
            grpc.__path__.append(health)
        return True
    return False


_add(os.environ.get("ROTSYNC_PYTHON_STUBS", "")) or _add(os.path.join(_HERE, "_generated"))

try:
    pb = importlib.import_module("rotsync.v1.rotsync_pb2")
    pb_grpc = importlib.import_module("rotsync.v1.rotsync_pb2_grpc")
    health_pb2 = importlib.import_module("grpc.health.v1.health_pb2")
    health_pb2_grpc = importlib.import_module("grpc.health.v1.health_pb2_grpc")
except ImportError as e:  # pragma: no cover - depends on the installation
    raise ImportError(
        "rotsync_client needs the generated stubs: run client/python/generate-stubs, "
        "or set ROTSYNC_PYTHON_STUBS to a directory holding rotsync/v1/rotsync_pb2.py "
        f"({e})") from e
