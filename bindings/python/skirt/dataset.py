"""dataset.py: capture datasets (a folder of scans with body parameters per frame): synthesis with the
procedural body in a simulated outfit, opening folders, and reading frames as numpy arrays."""
import ctypes
import enum

import numpy as np

from ._errors import SkirtError, Status, check
from ._handle import Handle, created
from ._lib import SynthOptions, lib
from ._util import FLOAT_P, Progress, cstr, ptr, split_value


class Split(enum.IntEnum):
    TRAIN = 0
    TEST = 1


class Dataset(Handle):
    """A capture sequence split into train and test frames."""
    _destroy = staticmethod(lib.skirt_dataset_destroy)
    _what = "dataset"

    @classmethod
    def synthesize(cls, ctx, folder, outfit="long_dress", train_frames=120, test_frames=40, scan_points=40000, seed=1,
                   use_bvh=True, raw_scan=False, progress=None):
        """Writes a synthetic dataset folder (procedural body, simulated outfit) and opens it.
        progress(stage, fraction, message) returning True cancels (SkirtError CANCELLED)."""
        o = SynthOptions()
        lib.skirt_synth_options_init(ctypes.byref(o))
        outfit_b = cstr(outfit)
        o.outfit = outfit_b
        o.train_frames, o.test_frames, o.scan_points, o.seed = train_frames, test_frames, scan_points, seed
        o.use_bvh, o.raw_scan = int(bool(use_bvh)), int(bool(raw_scan))
        p = Progress(progress)
        o.progress = p.c_fn
        h = ctypes.c_void_p()
        p.finish(lib.skirt_dataset_synthesize(ctx.handle, cstr(str(folder)), ctypes.byref(o), ctypes.byref(h)),
                 ctx.handle)
        return cls(h)

    @classmethod
    def open(cls, folder):
        """Opens and validates a dataset folder (SkirtError FORMAT/IO naming the bad file otherwise)."""
        return cls(created(lib.skirt_dataset_open, cstr(str(folder))))

    def frame_count(self, split="train"):
        n = ctypes.c_int32()
        check(lib.skirt_dataset_frame_count(self.handle, split_value(split), ctypes.byref(n)))
        return n.value

    def scan(self, split, frame):
        """(points, normals) of one frame's scan, each (N, 3) float32."""
        s = split_value(split)
        n = ctypes.c_size_t()
        check(lib.skirt_dataset_scan(self.handle, s, frame, None, None, 0, ctypes.byref(n)))
        pts = np.empty((n.value, 3), np.float32)
        nrm = np.empty((n.value, 3), np.float32)
        check(lib.skirt_dataset_scan(self.handle, s, frame, ptr(pts), ptr(nrm), pts.size, ctypes.byref(n)))
        return pts, nrm

    @property
    def joints(self):
        """J, the joint count of the dataset's body (a pose holds J*3 floats)."""
        j = ctypes.c_int32()
        check(lib.skirt_dataset_joint_count(self.handle, ctypes.byref(j)))
        return j.value

    def pose(self, split, frame, joints=None):
        """(pose (joints*3,), trans (3,)) of one frame; joints defaults to the dataset body's joint count."""
        if joints is None:
            joints = self.joints
        pose = np.full(joints * 3, np.nan, np.float32)  # NaN marks floats the call did not write
        trans = np.empty(3, np.float32)
        check(lib.skirt_dataset_pose(self.handle, split_value(split), frame, ptr(pose), pose.size,
                                     trans.ctypes.data_as(FLOAT_P)))
        if np.isnan(pose[-3:]).any():
            raise SkirtError(Status.INVALID_SIZE, f"dataset_pose: the frame has fewer than joints={joints} joints")
        return pose, trans
