"""body.py: body models (the built-in procedural body or a user's SMPL-family .npz): posing and UV
position maps, numpy in and out."""
import ctypes

import numpy as np

from ._errors import SkirtError, Status, check
from ._handle import Handle, created
from ._lib import ProceduralOptions, lib
from ._util import cstr, poses_array, ptr, trans_array


class Body(Handle):
    """A body model in host memory, usable with any context."""
    _destroy = staticmethod(lib.skirt_body_destroy)
    _what = "body"

    def __init__(self, h):
        super().__init__(h)
        v, j, f = ctypes.c_int32(), ctypes.c_int32(), ctypes.c_int32()
        check(lib.skirt_body_info(self.handle, ctypes.byref(v), ctypes.byref(j), ctypes.byref(f)))
        self.num_vertices, self.num_joints, self.num_faces = v.value, j.value, f.value

    @classmethod
    def procedural(cls, height=1.70, girth=1.0, hips=1.0, target_vertices=7000):
        """The built-in procedural body (SMPL's 24-joint tree, no external data)."""
        o = ProceduralOptions()
        lib.skirt_procedural_options_init(ctypes.byref(o))
        o.height, o.girth, o.hips, o.target_vertices = height, girth, hips, target_vertices
        return cls(created(lib.skirt_body_create_procedural, ctypes.byref(o)))

    @classmethod
    def load_npz(cls, path):
        """A user's SMPL / SMPL+H / SMPL-X .npz."""
        return cls(created(lib.skirt_body_load_npz, cstr(str(path))))

    def pose(self, ctx, poses, trans=None):
        """Posed vertices (frames, V, 3) from axis-angle poses ((F,) J*3 or (F,) J x 3) and optional (F, 3) trans."""
        p = poses_array(poses, self.num_joints)
        frames = p.shape[0]
        t = trans_array(trans, frames)
        out = np.empty((frames, self.num_vertices, 3), np.float32)
        ctx.check(lib.skirt_body_pose(ctx.handle, self.handle, ptr(p), ptr(t), frames, ptr(out), out.size))
        return out

    def posmap(self, ctx, pose, trans=None, resolution=128):
        """The UV position map (resolution, resolution, 3) of one posed frame; background 0."""
        p = poses_array(pose, self.num_joints, "pose")
        if p.shape[0] != 1:
            raise SkirtError(Status.INVALID_SIZE, f"pose: one frame expected, got {p.shape[0]}")
        t = trans_array(trans, 1)
        out = np.empty((resolution, resolution, 3), np.float32)
        ctx.check(lib.skirt_body_posmap(ctx.handle, self.handle, ptr(p), ptr(t), resolution, ptr(out), out.size))
        return out
