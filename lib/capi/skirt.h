/* skirt.h: the C API of skirt, a portable OpenCL library for SkiRT clothed-avatar learning.
 *
 * Usage:
 *   skirt_context_options o;
 *   skirt_context_options_init(&o);            // defaults: first GPU, else first device
 *   skirt_context* ctx = NULL;
 *   if (skirt_context_create(&o, &ctx) != SKIRT_OK) { puts(skirt_last_error()); return 1; }
 *   ...                                        // every fallible call returns a skirt_status;
 *   puts(skirt_context_last_error(ctx));       // the context keeps the last message
 *   skirt_context_destroy(ctx);                // NULL-safe
 *
 * Rules that hold for every function:
 *  - Handles are opaque. Each *_create has a matching *_destroy, which accepts NULL.
 *  - Every fallible call returns skirt_status; SKIRT_OK is 0. New codes may be added in later versions.
 *    The message of the last failure is kept per context (skirt_context_last_error) and, for calls made
 *    without a context or before one exists, per thread (skirt_last_error).
 *  - No C++ exception crosses this boundary; no call aborts the process on bad input.
 *  - Options structs start with struct_size: call the *_init function first, which sets it and the
 *    defaults; fields added in later versions keep their defaults for older callers.
 *  - Strings returned as const char* are owned by skirt and valid until the next call on the same
 *    context (or thread, for skirt_last_error); copy them if you keep them.
 *
 * Threading: functions without a context argument are thread-safe. A context and everything created
 * from it must be used by one thread at a time (no internal locking); different contexts may be used
 * concurrently from different threads.
 */
#ifndef SKIRT_H
#define SKIRT_H

#include <stddef.h>
#include <stdint.h>

#if defined(_WIN32)
#if defined(SKIRT_BUILDING_LIBRARY)
#define SKIRT_API __declspec(dllexport)
#else
#define SKIRT_API __declspec(dllimport)
#endif
#else
#define SKIRT_API __attribute__((visibility("default")))
#endif

#if defined(__GNUC__)
#define SKIRT_NODISCARD __attribute__((warn_unused_result))
#else
#define SKIRT_NODISCARD
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* ---- Version --------------------------------------------------------------------------------- */
#define SKIRT_VERSION_MAJOR 0
#define SKIRT_VERSION_MINOR 1
#define SKIRT_VERSION_PATCH 0
#define SKIRT_VERSION_STRING "0.1.0"
/* Compare with the macros to check that the header matches the library. */
SKIRT_API int skirt_version_major(void);
SKIRT_API int skirt_version_minor(void);
SKIRT_API int skirt_version_patch(void);
SKIRT_API const char* skirt_version_string(void);

/* ---- Status ---------------------------------------------------------------------------------- */
typedef enum skirt_status {
  SKIRT_OK = 0,
  SKIRT_ERROR_INVALID_ARGUMENT = 1, /* NULL pointer or handle, out-of-range option, unknown key */
  SKIRT_ERROR_INVALID_SIZE = 2,     /* array sizes that do not match what the call expects */
  SKIRT_ERROR_INVALID_VALUE = 3,    /* NaN/Inf or otherwise unusable numbers (e.g. a NaN pose) */
  SKIRT_ERROR_IO = 4,               /* a file could not be opened, read, written or renamed */
  SKIRT_ERROR_FORMAT = 5,           /* a file is malformed or damaged */
  SKIRT_ERROR_VERSION = 6,          /* a file written by a newer version of skirt */
  SKIRT_ERROR_NO_DEVICE = 7,        /* no OpenCL platform or no device matches the request */
  SKIRT_ERROR_DEVICE = 8,           /* an OpenCL call failed */
  SKIRT_ERROR_BUILD = 9,            /* a kernel failed to compile; the message holds the build log */
  SKIRT_ERROR_OUT_OF_MEMORY = 10,   /* host or device allocation failed */
  SKIRT_ERROR_CANCELLED = 11,       /* a progress callback asked to stop */
  SKIRT_ERROR_UNSUPPORTED = 12,     /* the device or this build lacks a required feature */
  SKIRT_ERROR_INTERNAL = 13         /* a bug in skirt: please report it with the message */
} skirt_status;

/* A short constant description of a status ("invalid argument"); never NULL. */
SKIRT_API const char* skirt_status_string(skirt_status status);

/* The message of the last failed call made on this thread (any context); "" if none. */
SKIRT_API const char* skirt_last_error(void);

/* ---- Devices --------------------------------------------------------------------------------- */
typedef enum skirt_device_type {
  SKIRT_DEVICE_ANY = 0,
  SKIRT_DEVICE_GPU = 1,
  SKIRT_DEVICE_CPU = 2,
  SKIRT_DEVICE_ACCELERATOR = 3
} skirt_device_type;

typedef struct skirt_device_info {
  uint32_t struct_size; /* set by skirt_device_info_init */
  int32_t platform_index;
  int32_t device_index; /* within its platform */
  skirt_device_type type;
  char platform_name[128];
  char platform_version[128];
  char device_name[128];
  char device_vendor[128];
  char device_version[128];
  char driver_version[128];
  uint32_t compute_units;
  uint64_t global_mem_bytes;
  uint64_t max_alloc_bytes;
  uint64_t max_work_group_size;
  int32_t fp64; /* 1 if doubles are supported */
} skirt_device_info;

SKIRT_API void skirt_device_info_init(skirt_device_info* info);
/* Number of OpenCL devices over all platforms (0, not an error, when no driver is installed). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_device_count(size_t* count);
/* Properties of device `index` in the order of skirt_device_count. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_device_get(size_t index, skirt_device_info* info);

/* ---- Context --------------------------------------------------------------------------------- */
typedef struct skirt_context skirt_context;

typedef struct skirt_context_options {
  uint32_t struct_size;
  int32_t platform_index;        /* -1: any */
  int32_t device_index;          /* -1: any (index within the platform) */
  const char* device_name;       /* case-insensitive substring of the device name, or NULL */
  skirt_device_type device_type; /* SKIRT_DEVICE_ANY by default */
  int32_t use_environment;       /* 1 (default): SKIRT_PLATFORM / SKIRT_DEVICE override the fields above */
  const char* cache_dir;         /* NULL: SKIRT_CACHE_DIR, else ~/.cache/skirt; "off" disables disk caches */
  int32_t profiling;             /* 1: enable OpenCL profiling on the queue */
} skirt_context_options;

SKIRT_API void skirt_context_options_init(skirt_context_options* options);

/* Creates a context on the chosen device (default: the first GPU, else the first device).
 * options may be NULL for the defaults. *out must be freed with skirt_context_destroy. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_create(const skirt_context_options* options, skirt_context** out);

/* Creates a context over a host application's OpenCL objects: cl_context and cl_command_queue passed
 * as void* (so this header needs no OpenCL headers). Both are retained by skirt and released by
 * skirt_context_destroy; the caller keeps its own references. The queue must be in-order. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_create_from_cl(void* cl_context, void* cl_command_queue,
                                                                    const skirt_context_options* options,
                                                                    skirt_context** out);

/* Frees a context; NULL is a harmless no-op. */
SKIRT_API void skirt_context_destroy(skirt_context* ctx);

/* The message of the last failed call on ctx ("" if none, a constant message if ctx is NULL). */
SKIRT_API const char* skirt_context_last_error(const skirt_context* ctx);

/* The device the context runs on. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_device_info(skirt_context* ctx, skirt_device_info* info);

/* The context's cl_context and cl_command_queue (borrowed: not retained for the caller). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_cl_handles(skirt_context* ctx, void** cl_context,
                                                                void** cl_command_queue);

/* A JSON description of the context: device, driver, caches, the GEMM tuning entry in force and the
 * CLBlast parameters. Writes at most `capacity` bytes (NUL included) to buf; *needed (if not NULL)
 * receives the full size. buf may be NULL with capacity 0 to query the size. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_info_json(skirt_context* ctx, char* buf, size_t capacity,
                                                               size_t* needed);

/* Compiles every embedded kernel program (filling the disk cache) so later calls start fast. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_warmup(skirt_context* ctx);

/* ---- GEMM self-test and tuning ------------------------------------------------------------------ */
typedef struct skirt_gemm_report {
  uint32_t struct_size;
  uint64_t m, n, k;     /* the shape run: C[m x n] = A[m x k] * B[k x n], the point-MLP layout */
  double gflops;        /* median over the timed runs */
  double seconds;       /* median seconds per call */
  double max_rel_error; /* against a double-precision host reference on sampled entries */
  char path[32];        /* "cpu", "clblast" or "skinny" */
} skirt_gemm_report;

SKIRT_API void skirt_gemm_report_init(skirt_gemm_report* report);

/* Runs one GEMM shape `repeats` times (after a warm-up) and checks it against the host. m, n, k = 0
 * picks the default 16384 x 256 x 256. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_gemm_selftest(skirt_context* ctx, uint64_t m, uint64_t n,
                                                                   uint64_t k, int repeats, skirt_gemm_report* report);

/* Progress for long calls: return nonzero to cancel (the call then returns SKIRT_ERROR_CANCELLED). */
typedef int (*skirt_progress_fn)(const char* stage, double fraction, const char* message, void* user);

typedef struct skirt_tune_options {
  uint32_t struct_size;
  double fraction;            /* share of CLBlast's Xgemm search space to try (default 0.02) */
  uint64_t m, n, k;           /* tuning shape (default 4096 x 256 x 256, our MLP layers) */
  skirt_progress_fn progress; /* may be NULL */
  void* user;
} skirt_tune_options;

SKIRT_API void skirt_tune_options_init(skirt_tune_options* options);

/* Runs CLBlast's tuners for this device at skirt's shapes, keeps the result if it beats the entry in
 * force (measured in the same run), stores it in the cache folder (where it wins over the built-in
 * entry on later runs) and applies it. Takes minutes. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_tune(skirt_context* ctx, const skirt_tune_options* options);

/* ---- Body models ------------------------------------------------------------------------------ */
/* A body model in host memory (SMPL family or the built-in procedural body). Owned by the caller;
 * free with skirt_body_destroy. Usable with any context. */
typedef struct skirt_body skirt_body;

typedef struct skirt_procedural_options {
  uint32_t struct_size;
  float height;            /* metres, default 1.70 */
  float girth;             /* limb and torso thickness factor, default 1 */
  float hips;              /* pelvis width factor, default 1 */
  int32_t target_vertices; /* default 7000 */
} skirt_procedural_options;

SKIRT_API void skirt_procedural_options_init(skirt_procedural_options* options);
/* The built-in procedural body (no external data; SMPL's 24-joint tree). options may be NULL. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_body_create_procedural(const skirt_procedural_options* options,
                                                                    skirt_body** out);
/* A user's SMPL / SMPL+H / SMPL-X .npz (SMPL-X is merged to 22 joints). The file is read, never copied. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_body_load_npz(const char* path, skirt_body** out);
SKIRT_API void skirt_body_destroy(skirt_body* body);
/* Counts; any pointer may be NULL. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_body_info(const skirt_body* body, int32_t* num_vertices,
                                                       int32_t* num_joints, int32_t* num_faces);
/* Poses `frames` frames: poses is frames*J*3 axis-angle floats, trans frames*3 floats (or NULL for
 * zero). Writes frames*V*3 posed vertices to `vertices` (capacity in floats). NaN/Inf poses give
 * SKIRT_ERROR_INVALID_VALUE, a small buffer SKIRT_ERROR_INVALID_SIZE. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_body_pose(skirt_context* ctx, const skirt_body* body, const float* poses,
                                                       const float* trans, int32_t frames, float* vertices,
                                                       size_t capacity);
/* The UV position map of one posed frame at resolution x resolution: [row][col][xyz], background 0. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_body_posmap(skirt_context* ctx, const skirt_body* body, const float* pose,
                                                         const float* trans, int32_t resolution, float* out,
                                                         size_t capacity);

/* ---- Datasets -------------------------------------------------------------------------------- */
/* A capture sequence: scans with normals and body parameters per frame, split into train and test
 * (the folder format is documented in the README). Free with skirt_dataset_destroy. */
typedef struct skirt_dataset skirt_dataset;

typedef enum skirt_split { SKIRT_SPLIT_TRAIN = 0, SKIRT_SPLIT_TEST = 1 } skirt_split;

typedef struct skirt_synth_options {
  uint32_t struct_size;
  const char* outfit;   /* "short_skirt", "long_skirt", "long_dress", "tshirt_trousers", "jacket_trousers"
                           (default long_dress) */
  int32_t train_frames; /* default 120 */
  int32_t test_frames;  /* default 40 */
  int32_t scan_points;  /* default 40000 */
  uint32_t seed;        /* default 1 */
  int32_t use_bvh;      /* 1 (default): CMU motion from assimp-testmodels when installed */
  int32_t raw_scan;     /* 1: cut scanner-like holes */
  skirt_progress_fn progress;
  void* user;
} skirt_synth_options;

SKIRT_API void skirt_synth_options_init(skirt_synth_options* options);
/* Synthesises a dataset folder (the procedural body in a simulated outfit) and opens it. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_dataset_synthesize(skirt_context* ctx, const char* folder,
                                                                const skirt_synth_options* options,
                                                                skirt_dataset** out);
/* Opens and validates a dataset folder; malformed folders give SKIRT_ERROR_FORMAT naming the file. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_dataset_open(const char* folder, skirt_dataset** out);
SKIRT_API void skirt_dataset_destroy(skirt_dataset* dataset);
SKIRT_API SKIRT_NODISCARD skirt_status skirt_dataset_frame_count(const skirt_dataset* dataset, skirt_split split,
                                                                 int32_t* frames);
/* Scan points of one frame: *count receives the number of points; points/normals (count*3 floats each,
 * may be NULL to query the count) receive the data. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_dataset_scan(const skirt_dataset* dataset, skirt_split split,
                                                          int32_t frame, float* points, float* normals, size_t capacity,
                                                          size_t* count);
/* J, the joint count of the dataset's body: a frame's pose holds J*3 floats. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_dataset_joint_count(const skirt_dataset* dataset, int32_t* joints);
/* The body pose (J*3 floats) and translation (3 floats) of one frame. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_dataset_pose(const skirt_dataset* dataset, skirt_split split,
                                                          int32_t frame, float* pose, size_t capacity, float trans[3]);

/* ---- Training and avatars ------------------------------------------------------------------------ */
typedef struct skirt_avatar skirt_avatar;

typedef struct skirt_train_options {
  uint32_t struct_size;
  const char* preset;         /* "quick" (default) or "paper" */
  const char* method;         /* "skirt" (default), "pop", "ablation_a", "ablation_b", "ablation_c" */
  const char* overrides_json; /* JSON object of config overrides, or NULL; unknown keys are refused */
  const char* checkpoint_dir; /* NULL: no checkpoints */
  int32_t resume;             /* 1 (default): continue from checkpoints in checkpoint_dir */
  /* stage "coarse", "field" (the LBS field and warm-up) or "fine"; fraction: the share of the whole
   * job's estimated time done, so elapsed * (1 - fraction) / fraction is the estimated time left (one
   * estimate over all stages); return nonzero to cancel */
  skirt_progress_fn progress;
  void* user;
} skirt_train_options;

SKIRT_API void skirt_train_options_init(skirt_train_options* options);
/* The resolved configuration of (preset, method, overrides) as JSON (as skirt_context_info_json). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_config_json(const skirt_train_options* options, char* buf, size_t capacity,
                                                         size_t* needed);
/* Trains on the dataset's train split. *out must be freed with skirt_avatar_destroy. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_train(skirt_context* ctx, const skirt_dataset* dataset,
                                                   const skirt_train_options* options, skirt_avatar** out);
/* Avatar files are versioned; a newer or damaged file gives SKIRT_ERROR_VERSION / SKIRT_ERROR_FORMAT. */
/* ---- Several outfits in one avatar ---------------------------------------------------------------
 * An avatar holds one or more outfits of one body: shared networks and one code per outfit (SkiRT's
 * n_outfits). Animation and evaluation use the selected outfit (the first after training or loading a
 * file). Avatar files from before this API hold one outfit, named by the dataset or "default". */

/* Trains one avatar on `count` datasets of the same body and shape, one outfit each, on their train
 * splits. names: `count` outfit names (1-64 characters of A-Z a-z 0-9 _ . -), or NULL for each
 * dataset's own: subject.json's "outfit" when it is a valid name, else the folder's name (the folders'
 * names for all when those clash). skirt_train is this with one dataset. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_train_outfits(skirt_context* ctx, const skirt_dataset* const* datasets,
                                                           const char* const* names, int32_t count,
                                                           const skirt_train_options* options, skirt_avatar** out);
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_outfit_count(const skirt_avatar* avatar, int32_t* count);
/* Outfit `index`'s name (in training order) into buf (as skirt_context_info_json); *selected (may be
 * NULL) gets 1 when it is the selected outfit. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_outfit_name(const skirt_avatar* avatar, int32_t index, char* buf,
                                                                size_t capacity, size_t* needed, int32_t* selected);
/* Selects the outfit that animation and evaluation use (SKIRT_ERROR_INVALID_ARGUMENT, listing the
 * outfits, for an unknown name); skirt_avatar_save stores the selection. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_select_outfit(skirt_avatar* avatar, const char* name);

/* A new outfit from one posed scan: the networks stay frozen, only a new code (initialised as the
 * reference, N(0, 0.01)) is optimised with the training losses against the scan and its body pose:
 * z_coarse (coarse_steps Adam steps), then z_fine (fine_steps). The outfit is added, not selected. */
typedef struct skirt_fit_options {
  uint32_t struct_size;
  const char* name;           /* the new outfit's name (required; must not be taken) */
  int32_t coarse_steps;       /* default 150; 0..100000 */
  int32_t fine_steps;         /* default 300; 0..100000 */
  float lr;                   /* the codes' Adam learning rate, default 5e-3; (0, 1] */
  uint32_t seed;              /* the initial codes' seed, default 1 */
  skirt_progress_fn progress; /* stage "coarse" or "fine"; return nonzero to cancel (the avatar is unchanged) */
  void* user;
} skirt_fit_options;
SKIRT_API void skirt_fit_options_init(skirt_fit_options* options);
/* The scan as count points and unit normals (count*3 floats each), the body pose as pose_count floats
 * (J*3 axis-angle of the avatar's body) and trans (3 floats, or NULL for 0). body: the avatar's body,
 * or NULL to rebuild it from the avatar. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_fit(skirt_context* ctx, skirt_avatar* avatar,
                                                        const skirt_body* body, const float* scan_points,
                                                        const float* scan_normals, size_t count, const float* pose,
                                                        size_t pose_count, const float* trans,
                                                        const skirt_fit_options* options);
/* The same from a dataset frame's two files: scan_ply (x y z nx ny nz per vertex) and pose_npz (poses
 * [J*3], trans [3], betas [S] as the avatar's body has). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_fit_files(skirt_context* ctx, skirt_avatar* avatar,
                                                              const char* scan_ply, const char* pose_npz,
                                                              const skirt_fit_options* options);

SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_save(const skirt_avatar* avatar, const char* path);
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_load(const char* path, skirt_avatar** out);
SKIRT_API void skirt_avatar_destroy(skirt_avatar* avatar);
/* The body the avatar was trained on, rebuilt from its description (the procedural body's parameters,
 * or the user's .npz, which must still be at its path with the same SHA-256). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_body(const skirt_avatar* avatar, skirt_body** out);
/* Points per animated frame. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_num_points(const skirt_avatar* avatar, int32_t* count);
/* Animates `frames` poses (frames*J*3 axis-angle, trans frames*3 or NULL): writes frames*N*3 points and
 * normals (capacity in floats, each). body: the avatar's body, or NULL to rebuild it from the avatar's
 * own description (always possible for the procedural body). Thread-safety: as the context. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_animate(skirt_context* ctx, skirt_avatar* avatar,
                                                            const skirt_body* body, const float* poses,
                                                            const float* trans, int32_t frames, float* points,
                                                            float* normals, size_t capacity);
/* The same into cl_mem buffers of the context's own cl_context (passed as void*): frames*N*3 floats
 * each, written by a kernel on the context's queue (no host copy), which is finished before returning.
 * Not retained. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_animate_cl(skirt_context* ctx, skirt_avatar* avatar,
                                                               const skirt_body* body, const float* poses,
                                                               const float* trans, int32_t frames, void* cl_points,
                                                               void* cl_normals);

/* Adaptive upsampling (paper §4.3), a post-process: per frame, points whose kNN radius is over
 * mean + 1.5 std weight the body faces they lie on; new surface samples are drawn there (probability
 * ∝ area × weight) and the network runs at them. Loop l adds samples / (l + 1) points. */
typedef struct skirt_upsample_options {
  uint32_t struct_size;
  int32_t loops;   /* 1 (default), in [0, 8]; 0: no upsampling */
  int32_t samples; /* points the first loop adds; 0 (default): the reference's 5000 per 47,911 points */
  uint32_t seed;   /* 0 (default): the samples are a function of (seed, frame, loop) */
} skirt_upsample_options;

SKIRT_API void skirt_upsample_options_init(skirt_upsample_options* options);
/* The most points an upsampled frame has: the stride, in points, of skirt_avatar_animate_upsampled. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_upsampled_max_points(const skirt_avatar* avatar,
                                                                         const skirt_upsample_options* options,
                                                                         int32_t* count);
/* skirt_avatar_animate with adaptive upsampling: frame f's points start at points + f*M*3 (M from
 * skirt_avatar_upsampled_max_points), counts[f] (frames entries) of them valid: the avatar's own N
 * points first, then the new samples; the rest of each slot is zero. capacity >= frames*M*3 floats.
 * Needs an avatar trained by this version or later for SkiRT (the coarse network is stored). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_animate_upsampled(skirt_context* ctx, skirt_avatar* avatar,
                                                                      const skirt_body* body, const float* poses,
                                                                      const float* trans, int32_t frames,
                                                                      const skirt_upsample_options* options,
                                                                      float* points, float* normals, size_t capacity,
                                                                      int32_t* counts);

/* ---- Metrics --------------------------------------------------------------------------------- */
typedef struct skirt_metrics {
  uint32_t struct_size;
  double cd; /* Chamfer (s2m + point-to-plane m2s), m^2, averaged over frames (Table 1: x1e4) */
  double s2m, m2s;
  double nml;                     /* normal L1, averaged over frames (Table 1: x10) */
  double radius_mean, radius_std; /* point uniformity: mean and spread of kNN radii (4 neighbours), m */
  int32_t frames;
} skirt_metrics;

SKIRT_API void skirt_metrics_init(skirt_metrics* metrics);
/* The paper's metrics of one predicted frame against one scan. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_metrics_compute(skirt_context* ctx, const float* pred_points,
                                                             const float* pred_normals, size_t pred_count,
                                                             const float* scan_points, const float* scan_normals,
                                                             size_t scan_count, skirt_metrics* out);
/* The avatar on a dataset split (its poses in, its scans as ground truth). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_evaluate(skirt_context* ctx, skirt_avatar* avatar,
                                                             const skirt_body* body, const skirt_dataset* dataset,
                                                             skirt_split split, skirt_metrics* out);
/* The same on adaptively upsampled clouds (metrics and uniformity of the grown clouds). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_evaluate_upsampled(skirt_context* ctx, skirt_avatar* avatar,
                                                                       const skirt_body* body,
                                                                       const skirt_dataset* dataset, skirt_split split,
                                                                       const skirt_upsample_options* options,
                                                                       skirt_metrics* out);

/* The posed naked body (body, or NULL for the dataset's) as the prediction on a dataset split: the
 * yardstick of a clothed avatar (radius_mean and radius_std are 0). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_body_evaluate(skirt_context* ctx, const skirt_body* body,
                                                           const skirt_dataset* dataset, skirt_split split,
                                                           skirt_metrics* out);

/* Options of skirt_avatar_evaluate_ex. */
typedef struct skirt_evaluate_options {
  uint32_t struct_size;
  const skirt_upsample_options* upsample; /* NULL (default): the avatar's own points; else adaptive upsampling */
  skirt_progress_fn progress;             /* stage "evaluate", fraction = frames done / frames; may be NULL */
  void* user;
} skirt_evaluate_options;

SKIRT_API void skirt_evaluate_options_init(skirt_evaluate_options* options);
/* skirt_avatar_evaluate, or with options->upsample skirt_avatar_evaluate_upsampled, with progress:
 * the callback runs once the split's frames are loaded (fraction 0) and after each batch of frames
 * (message "frames 8/16"); a nonzero return stops it with SKIRT_ERROR_CANCELLED (*out not written).
 * options may be NULL for the defaults. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_evaluate_ex(skirt_context* ctx, skirt_avatar* avatar,
                                                                const skirt_body* body, const skirt_dataset* dataset,
                                                                skirt_split split,
                                                                const skirt_evaluate_options* options,
                                                                skirt_metrics* out);

/* Where the error lives: the metrics split by body region. Every scan and predicted point belongs to the
   region of the dominant skinning joint of its nearest posed body vertex (the dataset's body). s2m is a
   mean over the region's scan points, m2s and nml over its predicted points; cd_share is the region's
   part of the split's cd (the shares sum to 1). */
typedef enum skirt_region {
  SKIRT_REGION_TORSO = 0, /* pelvis, spine, neck, collars */
  SKIRT_REGION_ARMS = 1,  /* shoulders to fingers */
  SKIRT_REGION_UPPER_LEGS = 2,
  SKIRT_REGION_LOWER_LEGS = 3, /* knees, ankles, feet */
  SKIRT_REGION_HEAD = 4
} skirt_region;
#define SKIRT_REGION_COUNT 5

typedef struct skirt_region_metrics {
  uint32_t struct_size;
  int32_t frames;
  double cd, nml; /* the whole split */
  int64_t scan_points[SKIRT_REGION_COUNT], pred_points[SKIRT_REGION_COUNT];
  double s2m[SKIRT_REGION_COUNT], m2s[SKIRT_REGION_COUNT], region_nml[SKIRT_REGION_COUNT];
  double cd_share[SKIRT_REGION_COUNT];
  /* The avatar's skinning weights at its predicted points against the body's at the nearest posed body
     vertex: weight_distance, half their L1 distance (0: the body's, 1: disjoint); leg_blend, the share of
     points whose left-leg and right-leg weights (hip, knee, ankle, foot) are both at least 0.15, i.e. move
     with both legs (a skirt's hem should, a trouser leg should not). Means over the region's predicted
     points. (Added in 0.1; a struct_size without them gets the fields above only.) */
  double weight_distance[SKIRT_REGION_COUNT], leg_blend[SKIRT_REGION_COUNT];
} skirt_region_metrics;

SKIRT_API void skirt_region_metrics_init(skirt_region_metrics* metrics);
/* "torso", "arms", "upper_legs", "lower_legs", "head"; NULL for another value. */
SKIRT_API const char* skirt_region_name(int32_t region);
SKIRT_API SKIRT_NODISCARD skirt_status skirt_avatar_evaluate_regions(skirt_context* ctx, skirt_avatar* avatar,
                                                                     const skirt_body* body,
                                                                     const skirt_dataset* dataset, skirt_split split,
                                                                     skirt_region_metrics* out);

/* ---- Points: rendering and files ------------------------------------------------------------------- */
typedef struct skirt_render_options {
  uint32_t struct_size;
  int32_t width, height; /* default 512 x 512 */
  float yaw_degrees;     /* camera yaw around the vertical axis, 0 = from the front (+z) */
  int32_t lambert;       /* 0 (default): colour by normal; 1: Lambert shading */
  int32_t local_spacing; /* 1: each splat at its point's own spacing (kNN radius), so sparse regions do not
                            set the size everywhere; 0 (default): one radius from the set's typical spacing.
                            (Added in 0.1; a struct_size without it reads as 0.) */
} skirt_render_options;

SKIRT_API void skirt_render_options_init(skirt_render_options* options);
/* Renders points (normals may be NULL) into width*height*4 RGBA bytes (capacity in bytes). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_render_points(const float* points, const float* normals, size_t count,
                                                           const skirt_render_options* options, uint8_t* rgba,
                                                           size_t capacity);
/* The same written to a PNG file (atomically). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_render_png(const float* points, const float* normals, size_t count,
                                                        const skirt_render_options* options, const char* path);
/* Reads a PLY point cloud or mesh (ascii or binary; LF, CRLF or CR line ends): *count gets the vertex
 * count and *has_normals 1 when the header declares nx ny nz (even for 0 points; else normals are
 * zero-filled). NULL buffers query the count; malformed files, and files without a 'vertex' element,
 * give SKIRT_ERROR_FORMAT with the line, field or the elements found in the message. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_ply_read(const char* path, float* points, float* normals, size_t capacity,
                                                      size_t* count, int32_t* has_normals);
/* Binary PLY with normals, coloured by normal as the SkiRT/POP reference writes them (normals may be NULL). */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_ply_write(const char* path, const float* points, const float* normals,
                                                       size_t count);

/* ---- Meshes: screened Poisson reconstruction of oriented points ------------------------------------
 * On the context's device: normals splatted on a grid fitted to the cloud, the screened Poisson equation
 * solved by full multigrid for an indicator, its level set at the samples' mean extracted by marching
 * cubes. Untrimmed meshes are closed (every edge in two faces) and oriented outward (normals must point
 * out of the surface). */
typedef struct skirt_mesh skirt_mesh;
typedef struct skirt_mesh_options {
  uint32_t struct_size;
  float cell;         /* fine grid spacing in the points' units; default 0.004 (4 mm on a person in metres) */
  int32_t resolution; /* > 0: cells along the cloud's longest side instead of `cell`; default 0 */
  float screening;    /* how strongly the surface keeps to the samples (>= 0); default 64 */
  float trim;         /* in [0, 1): > 0 drops faces where the sample density is below trim * its median
                         (opens holes where there were no samples); default 0 */
} skirt_mesh_options;

SKIRT_API void skirt_mesh_options_init(skirt_mesh_options* options);
/* Reconstructs a mesh from count points (points and normals count*3 floats each) into *mesh (destroy
 * with skirt_mesh_destroy). Fewer than 4 points, NULL normals, all points equal, or a zero normal give
 * SKIRT_ERROR_INVALID_ARGUMENT, NaN/Inf SKIRT_ERROR_INVALID_VALUE, with the reason in the message. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_points_to_mesh(skirt_context* ctx, const float* points,
                                                            const float* normals, size_t count,
                                                            const skirt_mesh_options* options, skirt_mesh** mesh);
SKIRT_API void skirt_mesh_destroy(skirt_mesh* mesh);
SKIRT_API SKIRT_NODISCARD skirt_status skirt_mesh_size(const skirt_mesh* mesh, size_t* vertices, size_t* faces);
/* Copies vertices*3 positions and vertex normals (either may be NULL); capacity in floats. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_mesh_vertices(const skirt_mesh* mesh, float* positions, float* normals,
                                                           size_t capacity);
/* Copies faces*3 vertex indices (0-based, counter-clockwise seen from outside); capacity in indices. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_mesh_faces(const skirt_mesh* mesh, int32_t* indices, size_t capacity);
/* Writes binary PLY or OBJ by the path's extension (.ply / .obj), through a temp file and a rename. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_mesh_write(const skirt_mesh* mesh, const char* path);
/* Renders the mesh (framed as skirt_render_points frames its vertices; options may be NULL) to a PNG. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_mesh_render_png(const skirt_mesh* mesh,
                                                             const skirt_render_options* options, const char* path);

/* ---- Motion ------------------------------------------------------------------------------------ */
/* A pose sequence for a body: read from a BVH clip (e.g. CMU motion capture, retargeted to the body's
 * joints) or a pose-sequence .npz (keys poses [F, J*3], trans [F, 3], frame_time). stride keeps every
 * stride-th frame; max_frames <= 0 keeps all. poses (capacity floats) receives frames*J*3 values and
 * trans frames*3; pass NULL buffers to query *frames first. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_motion_load(const skirt_body* body, const char* path, int32_t stride,
                                                         int32_t max_frames, float* poses, float* trans,
                                                         size_t capacity, int32_t* frames);

#ifdef __cplusplus
}
#endif

#endif /* SKIRT_H */
