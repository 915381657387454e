// nn_adam.cl: one Adam step (PyTorch's formula, no weight decay) over a contiguous parameter range.
// step_size = lr / (1 - beta1^t), inv_sqrt_bc2 = 1 / sqrt(1 - beta2^t). 16 parameters per work-item
// as float16 (PoCL leaves the scalar form unvectorised), the range's last n % 16 one by one. With
// zero_g the gradients are zeroed as they are read (their cache lines are already loaded: a separate
// fill of the store would read and write them again).
__kernel void skirt_nn_adam_step(__global float* p, __global float* g, __global float* m, __global float* v, uint off,
                                 uint n, float beta1, float beta2, float eps, float step_size, float inv_sqrt_bc2,
                                 int zero_g) {
  const uint i0 = 16 * get_global_id(0);
  if (i0 >= n) return;
  if (i0 + 16 <= n) {
    const uint i = off + i0;
    const float16 gi = vload16(0, g + i);
    if (zero_g) vstore16((float16)(0.f), 0, g + i);
    const float16 mi = beta1 * vload16(0, m + i) + (1.f - beta1) * gi;
    const float16 vi = beta2 * vload16(0, v + i) + (1.f - beta2) * gi * gi;
    vstore16(mi, 0, m + i);
    vstore16(vi, 0, v + i);
    vstore16(vload16(0, p + i) - step_size * mi / (sqrt(vi) * inv_sqrt_bc2 + eps), 0, p + i);
    return;
  }
  for (uint i = off + i0; i < off + n; ++i) {
    const float gi = g[i];
    if (zero_g) g[i] = 0.f;
    const float mi = beta1 * m[i] + (1.f - beta1) * gi;
    const float vi = beta2 * v[i] + (1.f - beta2) * gi * gi;
    m[i] = mi;
    v[i] = vi;
    p[i] -= step_size * mi / (sqrt(vi) * inv_sqrt_bc2 + eps);
  }
}
