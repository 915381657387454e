// field_query.cl: trilinear lookups of the LBS field (lib/field/field_query.cpp) at points given in
// physical coordinates. Points channel-first P[3][n_pad] (x row, y row, z row); output W[J][n_pad].
// Coordinates clamp to the grid's border (non-finite ones to the lower border); the clamped, trilinear
// weights are renormalised to sum to 1.

__kernel void skirt_field_query(__global const float* pts, const int n, const int n_pad, __global const float* field,
                                const int num_joints, const int nx, const int ny, const int nz, const float lox,
                                const float loy, const float loz, const float inv_hx, const float inv_hy,
                                const float inv_hz, __global float* out) {
  const int i = get_global_id(0);
  SKIRT_GUARD(i, n);
  const float u = fmin(fmax((pts[i] - lox) * inv_hx, 0.f), (float)(nx - 1));
  const float v = fmin(fmax((pts[n_pad + i] - loy) * inv_hy, 0.f), (float)(ny - 1));
  const float t = fmin(fmax((pts[2 * n_pad + i] - loz) * inv_hz, 0.f), (float)(nz - 1));
  const int ix = min((int)floor(u), nx - 2), iy = min((int)floor(v), ny - 2), iz = min((int)floor(t), nz - 2);
  const float fx = u - (float)ix, fy = v - (float)iy, fz = t - (float)iz;
  const int plane = nx * ny, nvox = plane * nz;
  const int b = iz * plane + iy * nx + ix;
  float sum = 0.f;
  for (int j = 0; j < num_joints; ++j) {
    __global const float* f = field + (size_t)j * nvox + b;
    const float c00 = mix(f[0], f[1], fx), c10 = mix(f[nx], f[nx + 1], fx);
    const float c01 = mix(f[plane], f[plane + 1], fx), c11 = mix(f[plane + nx], f[plane + nx + 1], fx);
    const float val = fmax(mix(mix(c00, c10, fy), mix(c01, c11, fy), fz), 0.f);
    out[(size_t)j * n_pad + i] = val;
    sum += val;
  }
  const float inv = sum > 0.f ? 1.f / sum : 0.f;
  for (int j = 0; j < num_joints; ++j) {
    const size_t o = (size_t)j * n_pad + i;
    out[o] = sum > 0.f ? out[o] * inv : 1.f / (float)num_joints;
  }
}
