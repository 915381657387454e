// nn_activation.cl: activation functions shared by kernels/nn_elementwise.cl and nn_batchnorm.cl
// (pulled in with a "//@requires nn_activation" line; no kernels of its own).
#ifndef SKIRT_NN_ACTIVATION_CL
#define SKIRT_NN_ACTIVATION_CL

// Activation codes shared with the host (nn/ops.hpp ActKind).
#define ACT_NONE 0
#define ACT_SOFTPLUS 1
#define ACT_LEAKY 2

// Activation value; p0/p1 = (beta, threshold) for softplus, (slope, unused) for leaky ReLU.
// Forced inline: a call inside a kernel keeps PoCL from vectorising across work-items (perf showed
// nn_act as its own symbol, one scalar call per element). Branch-free exp and log1p for softplus:
// PoCL's exp/log (precise or native) are scalar calls costing ~30 ns per element on the CPU, ten
// times the GEMM's share; these vectorise. Relative error ~2e-7.
// e^t for t <= 0 (t clamped at -30): Cody-Waite reduction by ln 2, degree-6 Taylor polynomial,
// exponent by bit shift.
// Each function exists for float and float16 (overloadable): kernels that process 16 consecutive
// elements per work-item get AVX-512 code however PoCL treats the work-item loop.
#define SKIRT_NN_ACT_FUNCS(T, AS_T, AS_I)                                                                          \
  __attribute__((always_inline, overloadable)) inline T nn_exp_neg(T t) {                                            \
    t = fmax(t, (T)(-30.f)); /* below, results are < 1e-13 and denormals would stall the CPU */                      \
    /* k = round(t / ln 2) by the 1.5 * 2^23 shifter: kf holds k in its low mantissa bits, so 2^k is    */           \
    /* (bits(kf) + 127) << 23 (the high bits shift out): no float -> int conversion, which PoCL's      */           \
    /* vector convert_int16 does element by element.                                                    */           \
    const T kf = t * 1.44269504f + 12582912.f;                                                                       \
    const T k = kf - 12582912.f;                                                                                     \
    T r = t - k * 0.693145751953125f - k * 1.428606765330187e-06f;                                                   \
    T p = 1.f +                                                                                                      \
          r * (1.f + r * (0.5f + r * (0.16666667f + r * (0.041666667f + r * (0.0083333333f + r * 0.0013888889f))))); \
    return p * AS_T((AS_I(kf) + 127) << 23);                                                                         \
  }                                                                                                                  \
  /* log(1 + e) for e in [0, 1] as e P(e), P a degree-8 Chebyshev fit of log1p(e) / e (relative error   */         \
  /* 1.9e-7 in float): no division (the atanh series' e / (2 + e) was one vdivps per 16 elements).      */         \
  __attribute__((always_inline, overloadable)) inline T nn_log1p_unit(T e) {                                         \
    const T p = 0.0783616677f + e * (-0.0295885075f + e * 0.00525345793f);                                           \
    return e * (1.f + e * (-0.499995023f + e * (0.333192706f + e * (-0.248443693f + e * (0.191114306f +              \
                                                                                           e * (-0.136747703f + e * p)))))); \
  }                                                                                                                  \
  /* Softplus as max(t, 0) + log(1 + e^-|t|), t = beta x (stable for both signs). Outputs below FLT_MIN              \
     are flushed: denormals (softplus of x < -0.83 at beta 100) make every later FMA on the CPU take a               \
     microcode assist, ~50x slower GEMMs. */                                                                         \
  __attribute__((always_inline, overloadable)) inline T nn_act(int kind, T x, float p0, float p1) {                  \
    if (kind == ACT_SOFTPLUS) {                                                                                      \
      T bx = p0 * x;                                                                                                 \
      const T y = bx > p1 ? x : (fmax(bx, (T)(0.f)) + nn_log1p_unit(nn_exp_neg(-fabs(bx)))) * (1.f / p0);           \
      return fabs(y) < FLT_MIN ? (T)(0.f) : y;                                                                       \
    }                                                                                                                \
    if (kind == ACT_LEAKY) return x > 0.f ? x : p0 * x;                                                              \
    return x;                                                                                                        \
  }                                                                                                                  \
  /* Derivative of the activation at pre-activation x (sigmoid(beta x), stable, flushed as above). */                \
  __attribute__((always_inline, overloadable)) inline T nn_act_grad(int kind, T x, float p0, float p1) {             \
    if (kind == ACT_SOFTPLUS) {                                                                                      \
      T bx = p0 * x;                                                                                                 \
      T e = nn_exp_neg(-fabs(bx));                                                                                   \
      T d = (T)(1.f) / (1.f + e); /* one division for both signs */                                                  \
      T g = bx >= 0.f ? d : (e < 1e-30f ? (T)(0.f) : e * d);                                                         \
      return bx > p1 ? (T)(1.f) : g;                                                                                 \
    }                                                                                                                \
    if (kind == ACT_LEAKY) return x > 0.f ? (T)(1.f) : (T)(p0);                                                      \
    return (T)(1.f);                                                                                                 \
  }

SKIRT_NN_ACT_FUNCS(float, as_float, as_int)
SKIRT_NN_ACT_FUNCS(float16, as_float16, as_int16)

#endif
