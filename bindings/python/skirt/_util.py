"""_util.py: shared helpers of the bindings: numpy arrays to C pointers, pose-array shapes, splits,
strings, and progress callbacks (Python exceptions inside them are carried across the C call)."""
import ctypes
import json

import numpy as np

from ._errors import Status, SkirtError, check
from ._lib import PROGRESS_FN

FLOAT_P = ctypes.POINTER(ctypes.c_float)


def f32(a, name, last=None):
    """a as a C-contiguous float32 array (copied only when needed); `last`: the required size of the last axis."""
    arr = np.ascontiguousarray(np.asarray(a, dtype=np.float32))
    if last is not None and (arr.ndim == 0 or arr.shape[-1] != last):
        raise SkirtError(Status.INVALID_SIZE, f"{name}: expected shape (..., {last}), got {arr.shape}")
    return arr


def ptr(arr):
    """A float* into a float32 array, or NULL for None."""
    return None if arr is None else arr.ctypes.data_as(FLOAT_P)


def poses_array(poses, joints, name="poses"):
    """Poses as (frames, joints*3) float32 from (J*3,), (J, 3), (F, J*3) or (F, J, 3)."""
    p = np.asarray(poses, dtype=np.float32)
    per = joints * 3
    if p.size == 0 or p.size % per != 0:
        raise SkirtError(Status.INVALID_SIZE, f"{name}: {p.size} floats is not a multiple of joints*3 = {per}")
    return np.ascontiguousarray(p.reshape(-1, per))


def trans_array(trans, frames):
    """Translations as (frames, 3) float32, or None."""
    if trans is None:
        return None
    t = np.ascontiguousarray(np.asarray(trans, dtype=np.float32).reshape(-1))
    if t.size != frames * 3:
        raise SkirtError(Status.INVALID_SIZE, f"trans: {t.size} floats, expected frames*3 = {frames * 3}")
    return t.reshape(frames, 3)


def points_array(points, name):
    """(N, 3) float32 points from any array of N*3 floats."""
    p = np.ascontiguousarray(np.asarray(points, dtype=np.float32))
    if p.size % 3 != 0:
        raise SkirtError(Status.INVALID_SIZE, f"{name}: {p.size} floats is not a multiple of 3")
    return p.reshape(-1, 3)


def split_value(split):
    """0 (train) or 1 (test) from 'train'/'test', a Split, or an int."""
    if isinstance(split, str):
        if split not in ("train", "test"):
            raise SkirtError(Status.INVALID_ARGUMENT, f"split '{split}' is not one of: train, test")
        return 0 if split == "train" else 1
    return int(split)


def cstr(s):
    """bytes for a const char* argument (None stays NULL)."""
    if s is None:
        return None
    return s.encode() if isinstance(s, str) else bytes(s)


def json_arg(obj):
    """A JSON string from a dict (or a JSON string), or None."""
    if obj is None:
        return None
    return cstr(obj if isinstance(obj, (str, bytes)) else json.dumps(obj))


def read_string(fn, *args, ctx=None):
    """Calls fn(*args, buf, capacity, needed) twice (size query, then fill) and returns the string."""
    needed = ctypes.c_size_t(0)
    check(fn(*args, None, 0, ctypes.byref(needed)), ctx)
    buf = ctypes.create_string_buffer(needed.value)
    check(fn(*args, buf, needed.value, ctypes.byref(needed)), ctx)
    return buf.value.decode("utf-8", "replace")


class Progress:
    """Wraps progress(stage, fraction, message) -> truthy to cancel as a C callback. An exception in
    the callback cancels the C call and is re-raised by finish()."""

    def __init__(self, fn):
        self.fn = fn
        self.error = None
        self.c_fn = PROGRESS_FN(self._call) if fn is not None else PROGRESS_FN()

    def _call(self, stage, fraction, message, user):
        try:
            return 1 if self.fn(stage.decode(), fraction, message.decode() if message else "") else 0
        except BaseException as e:  # noqa: B902 - carried over the C frame, re-raised in finish()
            self.error = e
            return 1

    def finish(self, status, ctx=None):
        if self.error is not None:
            raise self.error
        check(status, ctx)
