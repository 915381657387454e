"""points.py: point clouds: rendering to RGBA arrays or PNG files, PLY reading/writing, and pose
sequences (BVH clips retargeted to a body, or pose-sequence .npz files)."""
import ctypes

import numpy as np

from ._errors import SkirtError, Status, check
from ._lib import RenderOptions, lib
from ._util import cstr, points_array, ptr


def _render_args(points, normals, width, height, yaw_degrees, lambert, local_spacing=False):
    p = points_array(points, "points")
    n = None
    if normals is not None:
        n = points_array(normals, "normals")
        if n.shape != p.shape:
            raise SkirtError(Status.INVALID_SIZE, f"normals: shape {n.shape}, points have {p.shape}")
    o = RenderOptions()
    lib.skirt_render_options_init(ctypes.byref(o))
    o.width, o.height, o.yaw_degrees, o.lambert = width, height, yaw_degrees, int(bool(lambert))
    o.local_spacing = int(bool(local_spacing))
    return p, n, o


def render(points, normals=None, width=512, height=512, yaw_degrees=0.0, lambert=False, local_spacing=False):
    """Renders (N, 3) points into a (height, width, 4) uint8 RGBA image (coloured by normal, or Lambert);
    local_spacing: each splat at its point's own kNN radius."""
    p, n, o = _render_args(points, normals, width, height, yaw_degrees, lambert, local_spacing)
    img = np.empty((max(height, 0), max(width, 0), 4), np.uint8)
    check(lib.skirt_render_points(ptr(p), ptr(n), len(p), ctypes.byref(o),
                                  img.ctypes.data_as(ctypes.POINTER(ctypes.c_uint8)), img.size))
    return img


def render_png(path, points, normals=None, width=512, height=512, yaw_degrees=0.0, lambert=False,
               local_spacing=False):
    """The same written to a PNG file (atomically)."""
    p, n, o = _render_args(points, normals, width, height, yaw_degrees, lambert, local_spacing)
    check(lib.skirt_render_png(ptr(p), ptr(n), len(p), ctypes.byref(o), cstr(str(path))))


def read_ply(path):
    """(points (N, 3), normals (N, 3) or None when the file has none) from an ascii or binary PLY."""
    n = ctypes.c_size_t()
    has = ctypes.c_int32()
    check(lib.skirt_ply_read(cstr(str(path)), None, None, 0, ctypes.byref(n), ctypes.byref(has)))
    pts = np.empty((n.value, 3), np.float32)
    nrm = np.empty((n.value, 3), np.float32)
    check(lib.skirt_ply_read(cstr(str(path)), ptr(pts), ptr(nrm), pts.size, ctypes.byref(n), ctypes.byref(has)))
    return pts, (nrm if has.value else None)


def write_ply(path, points, normals=None):
    """A binary PLY (with normals and normal colours when normals are given)."""
    p = points_array(points, "points")
    n = None if normals is None else points_array(normals, "normals")
    if n is not None and n.shape != p.shape:
        raise SkirtError(Status.INVALID_SIZE, f"normals: shape {n.shape}, points have {p.shape}")
    check(lib.skirt_ply_write(cstr(str(path)), ptr(p), ptr(n), len(p)))


def load_motion(body, path, stride=1, max_frames=0):
    """(poses (F, J*3), trans (F, 3)) from a BVH clip (retargeted to body) or a pose-sequence .npz."""
    frames = ctypes.c_int32()
    b = cstr(str(path))
    check(lib.skirt_motion_load(body.handle, b, stride, max_frames, None, None, 0, ctypes.byref(frames)))
    poses = np.empty((frames.value, body.num_joints * 3), np.float32)
    trans = np.empty((frames.value, 3), np.float32)
    check(lib.skirt_motion_load(body.handle, b, stride, max_frames, ptr(poses), ptr(trans), poses.size,
                                ctypes.byref(frames)))
    return poses, trans
