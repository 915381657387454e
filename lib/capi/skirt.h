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
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_create(const skirt_context_options* options,
                                                            skirt_context** out);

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
  uint64_t m, n, k;       /* the shape run: C[m x n] = A[m x k] * B[k x n], the point-MLP layout */
  double gflops;          /* median over the timed runs */
  double seconds;         /* median seconds per call */
  double max_rel_error;   /* against a double-precision host reference on sampled entries */
  char path[32];          /* "clblast" or "skinny" */
} skirt_gemm_report;

SKIRT_API void skirt_gemm_report_init(skirt_gemm_report* report);

/* Runs one GEMM shape `repeats` times (after a warm-up) and checks it against the host. m, n, k = 0
 * picks the default 16384 x 256 x 256. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_gemm_selftest(skirt_context* ctx, uint64_t m, uint64_t n,
                                                                   uint64_t k, int repeats,
                                                                   skirt_gemm_report* report);

/* Progress for long calls: return nonzero to cancel (the call then returns SKIRT_ERROR_CANCELLED). */
typedef int (*skirt_progress_fn)(const char* stage, double fraction, const char* message, void* user);

typedef struct skirt_tune_options {
  uint32_t struct_size;
  double fraction;           /* share of CLBlast's Xgemm search space to try (default 0.02) */
  uint64_t m, n, k;          /* tuning shape (default 4096 x 256 x 256, our MLP layers) */
  skirt_progress_fn progress; /* may be NULL */
  void* user;
} skirt_tune_options;

SKIRT_API void skirt_tune_options_init(skirt_tune_options* options);

/* Runs CLBlast's tuners for this device at skirt's shapes, keeps the result if it beats the entry in
 * force (measured in the same run), stores it in the cache folder (where it wins over the built-in
 * entry on later runs) and applies it. Takes minutes. */
SKIRT_API SKIRT_NODISCARD skirt_status skirt_context_tune(skirt_context* ctx, const skirt_tune_options* options);

#ifdef __cplusplus
}
#endif

#endif /* SKIRT_H */
