"""_lib.py: loads libskirt and declares the C API (skirt.h) for ctypes: structs, callback type and
the argument/return types of every function. Mirrors skirt.h exactly; nothing here is public."""
from ctypes import (CFUNCTYPE, POINTER, Structure, c_char, c_char_p, c_double, c_float, c_int, c_int32, c_int64,
                    c_size_t, c_uint8, c_uint32, c_uint64, c_void_p)

from . import _find

# ---- Structs (same field order and types as skirt.h) -------------------------------------------------


class DeviceInfo(Structure):
    _fields_ = [("struct_size", c_uint32), ("platform_index", c_int32), ("device_index", c_int32),
                ("type", c_int), ("platform_name", c_char * 128), ("platform_version", c_char * 128),
                ("device_name", c_char * 128), ("device_vendor", c_char * 128), ("device_version", c_char * 128),
                ("driver_version", c_char * 128), ("compute_units", c_uint32), ("global_mem_bytes", c_uint64),
                ("max_alloc_bytes", c_uint64), ("max_work_group_size", c_uint64), ("fp64", c_int32)]


class ContextOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("platform_index", c_int32), ("device_index", c_int32),
                ("device_name", c_char_p), ("device_type", c_int), ("use_environment", c_int32),
                ("cache_dir", c_char_p), ("profiling", c_int32)]


class GemmReport(Structure):
    _fields_ = [("struct_size", c_uint32), ("m", c_uint64), ("n", c_uint64), ("k", c_uint64), ("gflops", c_double),
                ("seconds", c_double), ("max_rel_error", c_double), ("path", c_char * 32)]


# int (*)(const char* stage, double fraction, const char* message, void* user)
PROGRESS_FN = CFUNCTYPE(c_int, c_char_p, c_double, c_char_p, c_void_p)


class TuneOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("fraction", c_double), ("m", c_uint64), ("n", c_uint64),
                ("k", c_uint64), ("progress", PROGRESS_FN), ("user", c_void_p)]


class ProceduralOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("height", c_float), ("girth", c_float), ("hips", c_float),
                ("target_vertices", c_int32)]


class SynthOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("outfit", c_char_p), ("train_frames", c_int32), ("test_frames", c_int32),
                ("scan_points", c_int32), ("seed", c_uint32), ("use_bvh", c_int32), ("raw_scan", c_int32),
                ("progress", PROGRESS_FN), ("user", c_void_p)]


class TrainOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("preset", c_char_p), ("method", c_char_p),
                ("overrides_json", c_char_p), ("checkpoint_dir", c_char_p), ("resume", c_int32),
                ("progress", PROGRESS_FN), ("user", c_void_p)]


class FitOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("name", c_char_p), ("coarse_steps", c_int32), ("fine_steps", c_int32),
                ("lr", c_float), ("seed", c_uint32), ("progress", PROGRESS_FN), ("user", c_void_p)]


class Metrics(Structure):
    _fields_ = [("struct_size", c_uint32), ("cd", c_double), ("s2m", c_double), ("m2s", c_double),
                ("nml", c_double), ("radius_mean", c_double), ("radius_std", c_double), ("frames", c_int32)]


REGION_COUNT = 5  # SKIRT_REGION_COUNT


class RegionMetrics(Structure):
    _fields_ = [("struct_size", c_uint32), ("frames", c_int32), ("cd", c_double), ("nml", c_double),
                ("scan_points", c_int64 * REGION_COUNT), ("pred_points", c_int64 * REGION_COUNT),
                ("s2m", c_double * REGION_COUNT), ("m2s", c_double * REGION_COUNT),
                ("region_nml", c_double * REGION_COUNT), ("cd_share", c_double * REGION_COUNT),
                ("weight_distance", c_double * REGION_COUNT), ("leg_blend", c_double * REGION_COUNT)]


class UpsampleOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("loops", c_int32), ("samples", c_int32), ("seed", c_uint32)]


class EvaluateOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("upsample", POINTER(UpsampleOptions)), ("progress", PROGRESS_FN),
                ("user", c_void_p)]


class RenderOptions(Structure):
    _fields_ = [("struct_size", c_uint32), ("width", c_int32), ("height", c_int32), ("yaw_degrees", c_float),
                ("lambert", c_int32), ("local_spacing", c_int32)]


# ---- Loading (see _find.py for where the library is looked for) ------------------------------------

lib = _find.load()

_S = c_int  # skirt_status
_P = c_void_p
_FP = POINTER(c_float)
_SZ = c_size_t
_I = c_int32

# name: (restype, argtypes)
_PROTOTYPES = {
    "skirt_version_major": (c_int, []),
    "skirt_version_minor": (c_int, []),
    "skirt_version_patch": (c_int, []),
    "skirt_version_string": (c_char_p, []),
    "skirt_status_string": (c_char_p, [c_int]),
    "skirt_last_error": (c_char_p, []),
    "skirt_device_info_init": (None, [POINTER(DeviceInfo)]),
    "skirt_device_count": (_S, [POINTER(c_size_t)]),
    "skirt_device_get": (_S, [c_size_t, POINTER(DeviceInfo)]),
    "skirt_context_options_init": (None, [POINTER(ContextOptions)]),
    "skirt_context_create": (_S, [POINTER(ContextOptions), POINTER(_P)]),
    "skirt_context_create_from_cl": (_S, [_P, _P, POINTER(ContextOptions), POINTER(_P)]),
    "skirt_context_destroy": (None, [_P]),
    "skirt_context_last_error": (c_char_p, [_P]),
    "skirt_context_device_info": (_S, [_P, POINTER(DeviceInfo)]),
    "skirt_context_cl_handles": (_S, [_P, POINTER(_P), POINTER(_P)]),
    "skirt_context_info_json": (_S, [_P, c_char_p, _SZ, POINTER(_SZ)]),
    "skirt_context_warmup": (_S, [_P]),
    "skirt_gemm_report_init": (None, [POINTER(GemmReport)]),
    "skirt_context_gemm_selftest": (_S, [_P, c_uint64, c_uint64, c_uint64, c_int, POINTER(GemmReport)]),
    "skirt_tune_options_init": (None, [POINTER(TuneOptions)]),
    "skirt_context_tune": (_S, [_P, POINTER(TuneOptions)]),
    "skirt_procedural_options_init": (None, [POINTER(ProceduralOptions)]),
    "skirt_body_create_procedural": (_S, [POINTER(ProceduralOptions), POINTER(_P)]),
    "skirt_body_load_npz": (_S, [c_char_p, POINTER(_P)]),
    "skirt_body_destroy": (None, [_P]),
    "skirt_body_info": (_S, [_P, POINTER(_I), POINTER(_I), POINTER(_I)]),
    "skirt_body_pose": (_S, [_P, _P, _FP, _FP, _I, _FP, _SZ]),
    "skirt_body_posmap": (_S, [_P, _P, _FP, _FP, _I, _FP, _SZ]),
    "skirt_synth_options_init": (None, [POINTER(SynthOptions)]),
    "skirt_dataset_synthesize": (_S, [_P, c_char_p, POINTER(SynthOptions), POINTER(_P)]),
    "skirt_dataset_open": (_S, [c_char_p, POINTER(_P)]),
    "skirt_dataset_destroy": (None, [_P]),
    "skirt_dataset_frame_count": (_S, [_P, c_int, POINTER(_I)]),
    "skirt_dataset_scan": (_S, [_P, c_int, _I, _FP, _FP, _SZ, POINTER(_SZ)]),
    "skirt_dataset_pose": (_S, [_P, c_int, _I, _FP, _SZ, _FP]),
    "skirt_dataset_joint_count": (_S, [_P, POINTER(_I)]),
    "skirt_train_options_init": (None, [POINTER(TrainOptions)]),
    "skirt_config_json": (_S, [POINTER(TrainOptions), c_char_p, _SZ, POINTER(_SZ)]),
    "skirt_train": (_S, [_P, _P, POINTER(TrainOptions), POINTER(_P)]),
    "skirt_train_outfits": (_S, [_P, POINTER(_P), POINTER(c_char_p), _I, POINTER(TrainOptions), POINTER(_P)]),
    "skirt_avatar_outfit_count": (_S, [_P, POINTER(_I)]),
    "skirt_avatar_outfit_name": (_S, [_P, _I, c_char_p, _SZ, POINTER(_SZ), POINTER(_I)]),
    "skirt_avatar_select_outfit": (_S, [_P, c_char_p]),
    "skirt_fit_options_init": (None, [POINTER(FitOptions)]),
    "skirt_avatar_fit": (_S, [_P, _P, _P, _FP, _FP, _SZ, _FP, _SZ, _FP, POINTER(FitOptions)]),
    "skirt_avatar_fit_files": (_S, [_P, _P, c_char_p, c_char_p, POINTER(FitOptions)]),
    "skirt_avatar_save": (_S, [_P, c_char_p]),
    "skirt_avatar_load": (_S, [c_char_p, POINTER(_P)]),
    "skirt_avatar_destroy": (None, [_P]),
    "skirt_avatar_body": (_S, [_P, POINTER(_P)]),
    "skirt_avatar_num_points": (_S, [_P, POINTER(_I)]),
    "skirt_avatar_animate": (_S, [_P, _P, _P, _FP, _FP, _I, _FP, _FP, _SZ]),
    "skirt_avatar_animate_cl": (_S, [_P, _P, _P, _FP, _FP, _I, _P, _P]),
    "skirt_metrics_init": (None, [POINTER(Metrics)]),
    "skirt_metrics_compute": (_S, [_P, _FP, _FP, _SZ, _FP, _FP, _SZ, POINTER(Metrics)]),
    "skirt_avatar_evaluate": (_S, [_P, _P, _P, _P, c_int, POINTER(Metrics)]),
    "skirt_region_metrics_init": (None, [POINTER(RegionMetrics)]),
    "skirt_region_name": (c_char_p, [c_int32]),
    "skirt_avatar_evaluate_regions": (_S, [_P, _P, _P, _P, c_int, POINTER(RegionMetrics)]),
    "skirt_upsample_options_init": (None, [POINTER(UpsampleOptions)]),
    "skirt_avatar_upsampled_max_points": (_S, [_P, POINTER(UpsampleOptions), POINTER(_I)]),
    "skirt_avatar_animate_upsampled": (_S, [_P, _P, _P, _FP, _FP, _I, POINTER(UpsampleOptions), _FP, _FP, _SZ,
                                            POINTER(_I)]),
    "skirt_avatar_evaluate_upsampled": (_S, [_P, _P, _P, _P, c_int, POINTER(UpsampleOptions), POINTER(Metrics)]),
    "skirt_evaluate_options_init": (None, [POINTER(EvaluateOptions)]),
    "skirt_avatar_evaluate_ex": (_S, [_P, _P, _P, _P, c_int, POINTER(EvaluateOptions), POINTER(Metrics)]),
    "skirt_render_options_init": (None, [POINTER(RenderOptions)]),
    "skirt_render_points": (_S, [_FP, _FP, _SZ, POINTER(RenderOptions), POINTER(c_uint8), _SZ]),
    "skirt_render_png": (_S, [_FP, _FP, _SZ, POINTER(RenderOptions), c_char_p]),
    "skirt_ply_read": (_S, [c_char_p, _FP, _FP, _SZ, POINTER(_SZ), POINTER(_I)]),
    "skirt_ply_write": (_S, [c_char_p, _FP, _FP, _SZ]),
    "skirt_motion_load": (_S, [_P, c_char_p, _I, _I, _FP, _FP, _SZ, POINTER(_I)]),
}

for _name, (_res, _args) in _PROTOTYPES.items():
    _f = getattr(lib, _name)
    _f.restype = _res
    _f.argtypes = _args
