"""mesh.py: meshes from oriented points by screened Poisson reconstruction on the context's device
(skirt_points_to_mesh): vertices, vertex normals and faces as numpy arrays, and PLY/OBJ files.
The mesh functions' ctypes declarations live here, beside their only user."""
import ctypes
from ctypes import POINTER, Structure, c_char_p, c_float, c_int, c_int32, c_size_t, c_uint32, c_void_p

import numpy as np

from ._errors import SkirtError, Status, check
from ._handle import Handle
from ._lib import RenderOptions, lib
from ._util import cstr, points_array, ptr


class MeshOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("cell", c_float), ("resolution", c_int32), ("screening", c_float),
                ("trim", c_float)]


_FP = POINTER(c_float)
for _name, (_res, _args) in {
        "skirt_mesh_options_init": (None, [POINTER(MeshOptions)]),
        "skirt_points_to_mesh": (c_int, [c_void_p, _FP, _FP, c_size_t, POINTER(MeshOptions), POINTER(c_void_p)]),
        "skirt_mesh_destroy": (None, [c_void_p]),
        "skirt_mesh_size": (c_int, [c_void_p, POINTER(c_size_t), POINTER(c_size_t)]),
        "skirt_mesh_vertices": (c_int, [c_void_p, _FP, _FP, c_size_t]),
        "skirt_mesh_faces": (c_int, [c_void_p, POINTER(c_int32), c_size_t]),
        "skirt_mesh_write": (c_int, [c_void_p, c_char_p]),
        "skirt_mesh_render_png": (c_int, [c_void_p, POINTER(RenderOptions), c_char_p]),
}.items():
    _f = getattr(lib, _name)
    _f.restype = _res
    _f.argtypes = _args


class Mesh(Handle):
    """A triangle mesh; Mesh.from_points(ctx, points, normals) reconstructs one (closed unless trimmed)."""
    _destroy = lib.skirt_mesh_destroy
    _what = "mesh"

    @classmethod
    def from_points(cls, ctx, points, normals, cell=None, resolution=0, screening=None, trim=0.0):
        """Screened Poisson reconstruction of (N, 3) points with outward (N, 3) normals. cell: grid spacing in
        the points' units (None: the library's default, for people in metres), or resolution: cells along the
        longest side; screening: None for the library's default."""
        p = points_array(points, "points")
        if normals is None:
            raise SkirtError(Status.INVALID_ARGUMENT, "a mesh needs normals (oriented points)")
        n = points_array(normals, "normals")
        if n.shape != p.shape:
            raise SkirtError(Status.INVALID_SIZE, f"normals: shape {n.shape}, points have {p.shape}")
        o = MeshOptions()
        lib.skirt_mesh_options_init(ctypes.byref(o))
        if cell is not None:
            o.cell = cell
        if screening is not None:
            o.screening = screening
        o.resolution, o.trim = resolution, trim
        h = c_void_p()
        ctx.check(lib.skirt_points_to_mesh(ctx.handle, ptr(p), ptr(n), len(p), ctypes.byref(o), ctypes.byref(h)))
        return cls(h.value)

    def _sizes(self):
        v, f = c_size_t(), c_size_t()
        check(lib.skirt_mesh_size(self.handle, ctypes.byref(v), ctypes.byref(f)))
        return v.value, f.value

    @property
    def vertices(self):
        """(V, 3) float32 positions."""
        v = np.empty((self._sizes()[0], 3), np.float32)
        check(lib.skirt_mesh_vertices(self.handle, ptr(v), None, v.size))
        return v

    @property
    def normals(self):
        """(V, 3) float32 unit vertex normals (area-weighted), pointing outward."""
        n = np.empty((self._sizes()[0], 3), np.float32)
        check(lib.skirt_mesh_vertices(self.handle, None, ptr(n), n.size))
        return n

    @property
    def faces(self):
        """(F, 3) int32 vertex indices, counter-clockwise seen from outside."""
        f = np.empty((self._sizes()[1], 3), np.int32)
        check(lib.skirt_mesh_faces(self.handle, f.ctypes.data_as(POINTER(c_int32)), f.size))
        return f

    def write(self, path):
        """Binary PLY or OBJ, by the extension (.ply / .obj), written atomically."""
        check(lib.skirt_mesh_write(self.handle, cstr(str(path))))

    def render_png(self, path, width=512, height=512, yaw_degrees=0.0, lambert=False):
        """A PNG of the mesh, framed and shaded as skirt.render_png frames and shades points."""
        o = RenderOptions()
        lib.skirt_render_options_init(ctypes.byref(o))
        o.width, o.height, o.yaw_degrees, o.lambert = width, height, yaw_degrees, int(bool(lambert))
        check(lib.skirt_mesh_render_png(self.handle, ctypes.byref(o), cstr(str(path))))
