"""_handle.py: the base of the owned C handles (Context, Body, Dataset, Avatar): freed on close(), at the
end of a with-block, or by the garbage collector; and created(), the call pattern of their C constructors."""
import ctypes

from ._errors import SkirtError, Status, check


class Handle:
    _destroy = None  # the C destroy function, set by subclasses
    _what = "handle"

    def __init__(self, h):
        self._h = h

    @property
    def handle(self):
        if not self._h:
            raise SkirtError(Status.INVALID_ARGUMENT, f"{self._what} is closed")
        return self._h

    def close(self):
        if self._h:
            type(self)._destroy(self._h)
            self._h = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def __del__(self):
        self.close()


def created(fn, *args):
    """Calls a C constructor fn(*args, &handle), raises SkirtError on its status, returns the new handle."""
    h = ctypes.c_void_p()
    check(fn(*args, ctypes.byref(h)))
    return h
