// nn_adam.cl: one Adam step (PyTorch's formula, no weight decay) over a contiguous parameter range.
// step_size = lr / (1 - beta1^t), inv_sqrt_bc2 = 1 / sqrt(1 - beta2^t).
__kernel void skirt_nn_adam_step(__global float* p, __global const float* g, __global float* m, __global float* v,
                                 uint off, uint n, float beta1, float beta2, float eps, float step_size,
                                 float inv_sqrt_bc2) {
  uint i = get_global_id(0);
  if (i >= n) return;
  i += off;
  float gi = g[i];
  float mi = beta1 * m[i] + (1.f - beta1) * gi;
  float vi = beta2 * v[i] + (1.f - beta2) * gi * gi;
  m[i] = mi;
  v[i] = vi;
  p[i] -= step_size * mi / (sqrt(vi) * inv_sqrt_bc2 + eps);
}
