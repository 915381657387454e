"""context.py: OpenCL devices and skirt contexts (own device choice or a host's cl_context/queue)."""
import ctypes
import json
from dataclasses import dataclass

from ._errors import SkirtError, Status, check
from ._handle import Handle, created
from ._lib import ContextOptions, DeviceInfo, GemmReport, TuneOptions, lib
from ._util import Progress, cstr, read_string

_DEVICE_TYPES = {"any": 0, "gpu": 1, "cpu": 2, "accelerator": 3}


@dataclass
class Device:
    """One OpenCL device (skirt_device_info)."""
    platform_index: int
    device_index: int
    type: str
    platform_name: str
    platform_version: str
    device_name: str
    device_vendor: str
    device_version: str
    driver_version: str
    compute_units: int
    global_mem_bytes: int
    max_alloc_bytes: int
    max_work_group_size: int
    fp64: bool

    @staticmethod
    def _from(info):
        names = {v: k for k, v in _DEVICE_TYPES.items()}
        s = lambda b: b.decode("utf-8", "replace")  # noqa: E731
        return Device(info.platform_index, info.device_index, names.get(info.type, "any"), s(info.platform_name),
                      s(info.platform_version), s(info.device_name), s(info.device_vendor), s(info.device_version),
                      s(info.driver_version), info.compute_units, info.global_mem_bytes, info.max_alloc_bytes,
                      info.max_work_group_size, bool(info.fp64))


def _device_info():
    info = DeviceInfo()
    lib.skirt_device_info_init(ctypes.byref(info))
    return info


def devices():
    """Every OpenCL device over all platforms (an empty list when no driver is installed)."""
    n = ctypes.c_size_t(0)
    check(lib.skirt_device_count(ctypes.byref(n)))
    out = []
    for i in range(n.value):
        info = _device_info()
        check(lib.skirt_device_get(i, ctypes.byref(info)))
        out.append(Device._from(info))
    return out


def _options(platform_index, device_index, device_name, device_type, use_environment, cache_dir, profiling):
    o = ContextOptions()
    lib.skirt_context_options_init(ctypes.byref(o))
    o.platform_index = platform_index
    o.device_index = device_index
    o.device_name = cstr(device_name)
    if device_type not in _DEVICE_TYPES:
        valid = ", ".join(_DEVICE_TYPES)
        raise SkirtError(Status.INVALID_ARGUMENT, f"device_type '{device_type}' is not one of: {valid}")
    o.device_type = _DEVICE_TYPES[device_type]
    o.use_environment = 1 if use_environment else 0
    o.cache_dir = cstr(cache_dir)
    o.profiling = 1 if profiling else 0
    return o


class Context(Handle):
    """A skirt context on one OpenCL device (default: the first GPU, else the first device; the
    SKIRT_PLATFORM / SKIRT_DEVICE environment variables override unless use_environment=False).
    Use from one thread at a time; free early with close() or a with-block."""
    _destroy = staticmethod(lib.skirt_context_destroy)
    _what = "context"

    def __init__(self, device_name=None, device_type="any", platform_index=-1, device_index=-1, use_environment=True,
                 cache_dir=None, profiling=False, _handle=None):
        self._h = None
        if _handle is not None:
            self._h = _handle
            return
        o = _options(platform_index, device_index, device_name, device_type, use_environment, cache_dir, profiling)
        self._h = created(lib.skirt_context_create, ctypes.byref(o))

    @classmethod
    def from_cl(cls, cl_context, cl_queue, cache_dir=None):
        """A context over a host's cl_context and in-order cl_command_queue (as integers, e.g.
        pyopencl's .int_ptr); skirt retains both and releases them when the context is closed."""
        o = _options(-1, -1, None, "any", True, cache_dir, False)
        h = ctypes.c_void_p()
        check(lib.skirt_context_create_from_cl(ctypes.c_void_p(cl_context), ctypes.c_void_p(cl_queue),
                                               ctypes.byref(o), ctypes.byref(h)))
        return cls(_handle=h)

    def check(self, status):
        check(status, self.handle)

    @property
    def last_error(self):
        return lib.skirt_context_last_error(self._h).decode("utf-8", "replace")

    def device(self):
        info = _device_info()
        self.check(lib.skirt_context_device_info(self.handle, ctypes.byref(info)))
        return Device._from(info)

    def cl_handles(self):
        """(cl_context, cl_command_queue) as integers, borrowed (not retained for the caller)."""
        c, q = ctypes.c_void_p(), ctypes.c_void_p()
        self.check(lib.skirt_context_cl_handles(self.handle, ctypes.byref(c), ctypes.byref(q)))
        return c.value, q.value

    def info(self):
        """The context description (device, caches, GEMM tuning in force) as a dict."""
        return json.loads(read_string(lib.skirt_context_info_json, self.handle, ctx=self.handle))

    def warmup(self):
        """Compiles every kernel program (fills the disk cache)."""
        self.check(lib.skirt_context_warmup(self.handle))

    def gemm_selftest(self, m=0, n=0, k=0, repeats=5):
        """Times one GEMM shape and checks it against the host; returns a dict of the report."""
        r = GemmReport()
        lib.skirt_gemm_report_init(ctypes.byref(r))
        self.check(lib.skirt_context_gemm_selftest(self.handle, m, n, k, repeats, ctypes.byref(r)))
        return {"m": r.m, "n": r.n, "k": r.k, "gflops": r.gflops, "seconds": r.seconds,
                "max_rel_error": r.max_rel_error, "path": r.path.decode()}

    def tune(self, fraction=None, m=0, n=0, k=0, progress=None):
        """Runs CLBlast's tuners for this device (minutes); progress(stage, fraction, message) -> True cancels."""
        o = TuneOptions()
        lib.skirt_tune_options_init(ctypes.byref(o))
        if fraction is not None:
            o.fraction = fraction
        if m or n or k:
            o.m, o.n, o.k = m, n, k
        p = Progress(progress)
        o.progress = p.c_fn
        p.finish(lib.skirt_context_tune(self.handle, ctypes.byref(o)), self.handle)
