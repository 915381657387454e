"""skirt: Python bindings over libskirt's C API (ctypes, numpy arrays in and out).

    import skirt
    ctx = skirt.Context()
    body = skirt.Body.procedural()
    data = skirt.Dataset.synthesize(ctx, "data", outfit="short_skirt", train_frames=2, test_frames=1)
    avatar = skirt.Avatar.train(ctx, data, overrides={"fine": {"epochs": 1}})
    points, normals = avatar.animate(ctx, data.pose("test", 0)[0], body=body)

Every failing call raises SkirtError (.status: Status, .message). A context and the objects used with it
must be used from one thread at a time; functions without a context are thread-safe.
"""
from ._errors import SkirtError, Status
from ._lib import lib as _lib
from .avatar import Avatar, Metrics, RegionMetrics, config, metrics
from .body import Body
from .context import Context, Device, devices
from .dataset import Dataset, Split
from .mesh import Mesh
from .points import load_motion, read_ply, render, render_png, write_ply

__version__ = "0.1.0"


def library_version():
    """The version string of the loaded libskirt (the C library)."""
    return _lib.skirt_version_string().decode()


def status_string(status):
    """The library's short description of a status."""
    return _lib.skirt_status_string(int(status)).decode()


__all__ = ["Avatar", "Body", "Context", "Dataset", "Device", "Mesh", "Metrics", "RegionMetrics", "SkirtError",
           "Split", "Status", "config", "devices", "library_version", "load_motion", "metrics", "read_ply", "render",
           "render_png", "status_string", "write_ply"]
