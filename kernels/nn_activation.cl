// nn_activation.cl: activation functions shared by kernels/nn_elementwise.cl and nn_batchnorm.cl
// (pulled in with a "//@requires nn_activation" line; no kernels of its own).
#ifndef SKIRT_NN_ACTIVATION_CL
#define SKIRT_NN_ACTIVATION_CL

// Activation codes shared with the host (nn/ops.hpp ActKind).
#define ACT_NONE 0
#define ACT_SOFTPLUS 1
#define ACT_LEAKY 2

// Activation value; p0/p1 = (beta, threshold) for softplus, (slope, unused) for leaky ReLU.
// Branch-free exp and log1p for softplus: PoCL's exp/log (precise or native) are scalar calls costing
// ~30 ns per element on the CPU, ten times the GEMM's share; these vectorise. Relative error ~2e-7.
// e^t for t <= 0 (t clamped at -30): Cody-Waite reduction by ln 2, degree-6 Taylor polynomial,
// exponent by bit shift.
inline float nn_exp_neg(float t) {
  t = fmax(t, -30.f);  // below, results are < 1e-13 and denormal arithmetic would stall the CPU
  float k = floor(t * 1.44269504f + 0.5f);
  float r = t - k * 0.693145751953125f - k * 1.428606765330187e-06f;
  float p = 1.f + r * (1.f + r * (0.5f + r * (0.16666667f + r * (0.041666667f + r * (0.0083333333f + r * 0.0013888889f)))));
  return p * as_float(((int)k + 127) << 23);
}
// log(1 + e) for e in [0, 1] via atanh series in s = e / (2 + e) <= 1/3.
inline float nn_log1p_unit(float e) {
  float s = e / (2.f + e), s2 = s * s;
  return 2.f * s * (1.f + s2 * (0.33333333f + s2 * (0.2f + s2 * (0.14285714f + s2 * (0.11111111f + s2 * 0.09090909f)))));
}

// Softplus as max(t, 0) + log(1 + e^-|t|), t = beta x (stable for both signs).
inline float nn_act(int kind, float x, float p0, float p1) {
  if (kind == ACT_SOFTPLUS) {
    float bx = p0 * x;
    // Outputs below FLT_MIN are flushed: denormals (softplus of x < -0.83 at beta 100) make every later
    // FMA on the CPU take a microcode assist, ~50x slower GEMMs.
    const float y = bx > p1 ? x : (fmax(bx, 0.f) + nn_log1p_unit(nn_exp_neg(-fabs(bx)))) / p0;
    return fabs(y) < FLT_MIN ? 0.f : y;
  }
  if (kind == ACT_LEAKY) return x > 0.f ? x : p0 * x;
  return x;
}

// Derivative of the activation at pre-activation x.
inline float nn_act_grad(int kind, float x, float p0, float p1) {
  if (kind == ACT_SOFTPLUS) {
    float bx = p0 * x;
    if (bx > p1) return 1.f;
    float e = nn_exp_neg(-fabs(bx));  // sigmoid(beta x), stable for both signs
    return bx >= 0.f ? 1.f / (1.f + e) : (e < 1e-30f ? 0.f : e / (1.f + e));  // flushed as above
  }
  if (kind == ACT_LEAKY) return x > 0.f ? 1.f : p0;
  return 1.f;
}

#endif
