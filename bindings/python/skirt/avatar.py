"""avatar.py: training (one or several outfits), avatar files, the outfit list, fitting a new outfit to
one scan, animation (numpy out, or into a host's cl_mem buffers), evaluation, metrics and the resolved
training configuration."""
import ctypes
import json
from dataclasses import dataclass

import numpy as np

from ._errors import SkirtError, Status, check
from ._handle import Handle, created
from ._lib import REGION_COUNT
from ._lib import Metrics as _CMetrics
from ._lib import RegionMetrics as _CRegionMetrics
from ._lib import EvaluateOptions, FitOptions, TrainOptions, UpsampleOptions, lib
from ._util import Progress, cstr, json_arg, points_array, poses_array, ptr, read_string, split_value, trans_array
from .body import Body


@dataclass
class Metrics:
    """The paper's metrics: cd = s2m + m2s (m^2, Table 1 shows x1e4), nml (normal L1, Table 1 x10), the
    point-uniformity kNN radius mean/std (m), and the number of frames averaged."""
    cd: float
    s2m: float
    m2s: float
    nml: float
    radius_mean: float
    radius_std: float
    frames: int

    @staticmethod
    def _from(m):
        return Metrics(m.cd, m.s2m, m.m2s, m.nml, m.radius_mean, m.radius_std, m.frames)


@dataclass
class Region:
    """One body region's share of the metrics: s2m over its scan points, m2s and nml over its predicted
    points, cd_share its part of the split's CD; weight_distance (half the L1 distance of the avatar's
    skinning weights to the nearest body vertex's) and leg_blend (the share of points moving with both
    legs) over its predicted points."""
    scan_points: int
    pred_points: int
    s2m: float
    m2s: float
    nml: float
    cd_share: float
    weight_distance: float
    leg_blend: float


@dataclass
class RegionMetrics:
    """The metrics split by body region (torso, arms, upper_legs, lower_legs, head)."""
    cd: float
    nml: float
    frames: int
    regions: dict

    @staticmethod
    def _from(m):
        regions = {lib.skirt_region_name(k).decode(): Region(m.scan_points[k], m.pred_points[k], m.s2m[k], m.m2s[k],
                                                               m.region_nml[k], m.cd_share[k], m.weight_distance[k],
                                                               m.leg_blend[k])
                   for k in range(REGION_COUNT)}
        return RegionMetrics(m.cd, m.nml, m.frames, regions)


def _c_metrics():
    m = _CMetrics()
    lib.skirt_metrics_init(ctypes.byref(m))
    return m


def _upsample_options(loops, samples, seed):
    o = UpsampleOptions()
    lib.skirt_upsample_options_init(ctypes.byref(o))
    o.loops, o.samples, o.seed = int(loops), int(samples), int(seed)
    return o


def _train_options(preset, method, overrides, checkpoint_dir=None, resume=True):
    o = TrainOptions()
    lib.skirt_train_options_init(ctypes.byref(o))
    ck = None if checkpoint_dir is None else str(checkpoint_dir)
    keep = [cstr(preset), cstr(method), json_arg(overrides), cstr(ck)]  # the bytes must outlive the call
    o.preset, o.method, o.overrides_json, o.checkpoint_dir = keep
    o.resume = 1 if resume else 0
    return o, keep


def config(preset="quick", method="skirt", overrides=None):
    """The resolved training configuration of (preset, method, overrides) as a dict."""
    o, _keep = _train_options(preset, method, overrides)
    return json.loads(read_string(lib.skirt_config_json, ctypes.byref(o)))


def metrics(ctx, pred_points, pred_normals, scan_points, scan_normals):
    """The paper's metrics of one predicted frame against one scan ((N, 3) arrays)."""
    pp, pn = points_array(pred_points, "pred_points"), points_array(pred_normals, "pred_normals")
    sp, sn = points_array(scan_points, "scan_points"), points_array(scan_normals, "scan_normals")
    if pp.shape != pn.shape or sp.shape != sn.shape:
        raise SkirtError(Status.INVALID_SIZE, "metrics: points and normals must have the same shape")
    m = _c_metrics()
    ctx.check(lib.skirt_metrics_compute(ctx.handle, ptr(pp), ptr(pn), len(pp), ptr(sp), ptr(sn), len(sp),
                                        ctypes.byref(m)))
    return Metrics._from(m)


class Avatar(Handle):
    """A trained avatar: animate it with new poses, save/load it, evaluate it on a dataset."""
    _destroy = staticmethod(lib.skirt_avatar_destroy)
    _what = "avatar"

    def __init__(self, h):
        super().__init__(h)
        self._joints = None

    @classmethod
    def train(cls, ctx, dataset, preset="quick", method="skirt", overrides=None, checkpoint_dir=None, resume=True,
              progress=None):
        """Trains on the dataset's train split. overrides: a dict (or JSON string) of config overrides
        (unknown keys are refused); progress(stage, fraction, message) returning True cancels."""
        o, _keep = _train_options(preset, method, overrides, checkpoint_dir, resume)
        p = Progress(progress)
        o.progress = p.c_fn
        h = ctypes.c_void_p()
        p.finish(lib.skirt_train(ctx.handle, dataset.handle, ctypes.byref(o), ctypes.byref(h)), ctx.handle)
        return cls(h)

    @classmethod
    def train_outfits(cls, ctx, datasets, names=None, preset="quick", method="skirt", overrides=None,
                      checkpoint_dir=None, resume=True, progress=None):
        """One avatar over several datasets of one body, one outfit each (shared networks, one code per
        outfit). names: one per dataset, or None for the datasets' own (subject.json's outfit, else the
        folder's name)."""
        datasets = list(datasets)
        o, _keep = _train_options(preset, method, overrides, checkpoint_dir, resume)
        p = Progress(progress)
        o.progress = p.c_fn
        ds = (ctypes.c_void_p * max(1, len(datasets)))(*[d.handle for d in datasets])
        nm = None
        if names is not None:
            names = [cstr(str(n)) for n in names]
            if len(names) != len(datasets):
                raise SkirtError(Status.INVALID_ARGUMENT, "train_outfits: one name per dataset")
            nm = (ctypes.c_char_p * len(names))(*names)
        h = ctypes.c_void_p()
        p.finish(lib.skirt_train_outfits(ctx.handle, ds, nm, len(datasets), ctypes.byref(o), ctypes.byref(h)),
                 ctx.handle)
        return cls(h)

    @property
    def outfits(self):
        """The outfit names in training order."""
        n = ctypes.c_int32()
        check(lib.skirt_avatar_outfit_count(self.handle, ctypes.byref(n)))
        return [read_string(self._outfit_name, i) for i in range(n.value)]

    def _outfit_name(self, i, buf, cap, needed):
        return lib.skirt_avatar_outfit_name(self.handle, i, buf, cap, needed, None)

    @property
    def outfit(self):
        """The selected outfit (the one animation and evaluation use)."""
        for i, name in enumerate(self.outfits):
            sel = ctypes.c_int32()
            buf = ctypes.create_string_buffer(len(name.encode()) + 1)
            check(lib.skirt_avatar_outfit_name(self.handle, i, buf, len(buf), None, ctypes.byref(sel)))
            if sel.value:
                return name
        return None

    def select_outfit(self, name):
        check(lib.skirt_avatar_select_outfit(self.handle, cstr(str(name))))

    def fit(self, ctx, name, scan_points=None, scan_normals=None, pose=None, trans=None, scan_ply=None,
            pose_npz=None, coarse_steps=None, fine_steps=None, lr=None, seed=None, body=None, progress=None):
        """Adds outfit `name` fitted to one posed scan, the networks frozen: either arrays (points and
        normals (N, 3), pose (J*3,), trans (3,) or None) or a dataset frame's files (scan_ply, pose_npz).
        progress(stage, fraction, message) returning True cancels (the avatar is unchanged)."""
        o = FitOptions()
        lib.skirt_fit_options_init(ctypes.byref(o))
        keep = cstr(str(name))
        o.name = keep
        if coarse_steps is not None:
            o.coarse_steps = int(coarse_steps)
        if fine_steps is not None:
            o.fine_steps = int(fine_steps)
        if lr is not None:
            o.lr = float(lr)
        if seed is not None:
            o.seed = int(seed)
        p = Progress(progress)
        o.progress = p.c_fn
        if scan_ply is not None or pose_npz is not None:
            if scan_ply is None or pose_npz is None or scan_points is not None:
                raise SkirtError(Status.INVALID_ARGUMENT, "fit: give scan_ply and pose_npz, or the arrays")
            p.finish(lib.skirt_avatar_fit_files(ctx.handle, self.handle, cstr(str(scan_ply)), cstr(str(pose_npz)),
                                                ctypes.byref(o)), ctx.handle)
            return
        if scan_points is None or scan_normals is None or pose is None:
            raise SkirtError(Status.INVALID_ARGUMENT, "fit: scan_points, scan_normals and pose are required")
        sp, sn = points_array(scan_points, "scan_points"), points_array(scan_normals, "scan_normals")
        if sp.shape != sn.shape:
            raise SkirtError(Status.INVALID_SIZE, "fit: scan_points and scan_normals differ in shape")
        po = np.ascontiguousarray(np.asarray(pose, dtype=np.float32).reshape(-1))
        tr = None if trans is None else np.ascontiguousarray(np.asarray(trans, dtype=np.float32).reshape(-1))
        if tr is not None and tr.size != 3:
            raise SkirtError(Status.INVALID_SIZE, "fit: trans must have 3 values")
        p.finish(lib.skirt_avatar_fit(ctx.handle, self.handle, None if body is None else body.handle, ptr(sp), ptr(sn),
                                      len(sp), ptr(po), po.size, None if tr is None else ptr(tr), ctypes.byref(o)),
                 ctx.handle)

    @classmethod
    def load(cls, path):
        return cls(created(lib.skirt_avatar_load, cstr(str(path))))

    def save(self, path):
        check(lib.skirt_avatar_save(self.handle, cstr(str(path))))

    def body(self):
        """The body the avatar was trained on, rebuilt from its description."""
        return Body(created(lib.skirt_avatar_body, self.handle))

    @property
    def num_points(self):
        n = ctypes.c_int32()
        check(lib.skirt_avatar_num_points(self.handle, ctypes.byref(n)))
        return n.value

    def _poses(self, poses, trans, body):
        if body is not None:
            joints = body.num_joints
        else:
            if self._joints is None:
                with self.body() as b:
                    self._joints = b.num_joints
            joints = self._joints
        p = poses_array(poses, joints)
        return p, trans_array(trans, p.shape[0])

    def animate(self, ctx, poses, trans=None, body=None):
        """(points, normals), each (frames, N, 3) float32, for axis-angle poses ((F,) J*3 or (F,) J x 3)."""
        p, t = self._poses(poses, trans, body)
        frames, n = p.shape[0], self.num_points
        pts = np.empty((frames, n, 3), np.float32)
        nrm = np.empty((frames, n, 3), np.float32)
        ctx.check(lib.skirt_avatar_animate(ctx.handle, self.handle, body.handle if body else None, ptr(p), ptr(t),
                                           frames, ptr(pts), ptr(nrm), pts.size))
        return pts, nrm

    def animate_cl(self, ctx, poses, cl_points, cl_normals, trans=None, body=None):
        """Animates into two cl_mem buffers of the context's cl_context (integers, e.g. pyopencl's
        .int_ptr), frames*N*3 floats each; the context's queue is finished before returning."""
        p, t = self._poses(poses, trans, body)
        ctx.check(lib.skirt_avatar_animate_cl(ctx.handle, self.handle, body.handle if body else None, ptr(p), ptr(t),
                                              p.shape[0], ctypes.c_void_p(cl_points), ctypes.c_void_p(cl_normals)))

    def animate_upsampled(self, ctx, poses, trans=None, body=None, loops=1, samples=0, seed=0):
        """Animation with adaptive upsampling (paper 4.3): a list of (points, normals) per frame, each
        (n_f, 3) float32, the avatar's N points first and then the new samples. samples: points the
        first loop adds (0: the reference's 5000 per 47,911 points); loop l adds samples / (l + 1)."""
        p, t = self._poses(poses, trans, body)
        o = _upsample_options(loops, samples, seed)
        m = ctypes.c_int32()
        check(lib.skirt_avatar_upsampled_max_points(self.handle, ctypes.byref(o), ctypes.byref(m)))
        frames = p.shape[0]
        pts = np.zeros((frames, m.value, 3), np.float32)
        nrm = np.zeros((frames, m.value, 3), np.float32)
        counts = np.zeros(frames, np.int32)
        ctx.check(lib.skirt_avatar_animate_upsampled(ctx.handle, self.handle, body.handle if body else None, ptr(p),
                                                     ptr(t), frames, ctypes.byref(o), ptr(pts), ptr(nrm), pts.size,
                                                     counts.ctypes.data_as(ctypes.POINTER(ctypes.c_int32))))
        return [(pts[f, :counts[f]].copy(), nrm[f, :counts[f]].copy()) for f in range(frames)]

    def evaluate(self, ctx, dataset, split="test", body=None, upsample_loops=0, upsample_samples=0, progress=None):
        """Metrics of the avatar on a dataset split (its poses in, its scans as ground truth); with
        upsample_loops > 0, of its adaptively upsampled clouds. progress(stage, fraction, message) is
        called as frames are evaluated (fraction = frames done / frames); returning True cancels
        (SkirtError with Status.CANCELLED)."""
        m = _c_metrics()
        o = EvaluateOptions()
        lib.skirt_evaluate_options_init(ctypes.byref(o))
        if upsample_loops > 0:
            u = _upsample_options(upsample_loops, upsample_samples, 0)
            o.upsample = ctypes.pointer(u)
        p = Progress(progress)
        o.progress = p.c_fn
        p.finish(lib.skirt_avatar_evaluate_ex(ctx.handle, self.handle, body.handle if body else None, dataset.handle,
                                              split_value(split), ctypes.byref(o), ctypes.byref(m)), ctx.handle)
        return Metrics._from(m)

    def evaluate_regions(self, ctx, dataset, split="test", body=None):
        """Where the error lives: the metrics of a split by body region (each point assigned to the
        dominant joint's region of its nearest posed body vertex)."""
        m = _CRegionMetrics()
        lib.skirt_region_metrics_init(ctypes.byref(m))
        ctx.check(lib.skirt_avatar_evaluate_regions(ctx.handle, self.handle, body.handle if body else None,
                                                    dataset.handle, split_value(split), ctypes.byref(m)))
        return RegionMetrics._from(m)
