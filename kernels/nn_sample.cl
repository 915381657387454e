// nn_sample.cl: resampling ops on NCHW maps: bilinear x2 upsampling (PyTorch nn.Upsample, bilinear,
// align_corners=False) forward and backward (gather form, no atomics), and bilinear sampling of a
// map at per-point UVs (grid_sample, align_corners=True, zero padding) into channel-first point
// features, with its backward to the map (float atomic adds through atomic_cmpxchg).

// Source coordinate and taps of output index o for x2 upsampling of an axis of length n.
__attribute__((always_inline)) inline void up2_taps(int o, int n, int* i0, int* i1, float* l1) {
  float src = fmax(((float)o + 0.5f) * 0.5f - 0.5f, 0.f);
  int a = (int)src;
  *i0 = a;
  *i1 = a < n - 1 ? a + 1 : a;
  *l1 = src - (float)a;
}

// Weight of input index i in output index o (0 when o does not read i).
__attribute__((always_inline)) inline float up2_weight(int o, int i, int n) {
  int i0, i1;
  float l1;
  up2_taps(o, n, &i0, &i1, &l1);
  return (i0 == i ? 1.f - l1 : 0.f) + (i1 == i ? l1 : 0.f);
}

// y (2H x 2W) = upsample(x); launch (2W, 2H, C), every frame per work-item (no per-element division;
// helpers forced inline so PoCL vectorises along dimension 0).
__kernel void skirt_nn_upsample2_forward(__global const float* x, uint x_off, uint x_bs, uint h, uint w,
                                         __global float* y, uint y_off, uint y_bs, uint C, uint B) {
  uint ox = get_global_id(0), oy = get_global_id(1), c = get_global_id(2);
  uint ho = 2 * h, wo = 2 * w;
  if (ox >= wo || oy >= ho || c >= C) return;
  int y0, y1, x0, x1;
  float ly, lx;
  up2_taps(oy, h, &y0, &y1, &ly);
  up2_taps(ox, w, &x0, &x1, &lx);
  for (uint b = 0; b < B; ++b) {
    __global const float* xc = x + x_off + (size_t)b * x_bs + (size_t)c * h * w;
    float v = (1.f - ly) * ((1.f - lx) * xc[y0 * w + x0] + lx * xc[y0 * w + x1]) +
              ly * ((1.f - lx) * xc[y1 * w + x0] + lx * xc[y1 * w + x1]);
    y[y_off + (size_t)b * y_bs + ((size_t)c * ho + oy) * wo + ox] = v;
  }
}

// dx[iy][ix] (+)= sum over the output pixels 2i-1 .. 2i+2 per axis that read it; launch (W, H, C).
__kernel void skirt_nn_upsample2_backward(__global const float* dy, uint dy_off, uint dy_bs, __global float* dx,
                                          uint dx_off, uint dx_bs, uint h, uint w, uint C, uint B, int accumulate) {
  uint ix = get_global_id(0), iy = get_global_id(1), c = get_global_id(2);
  if (ix >= w || iy >= h || c >= C) return;
  int ho = 2 * h, wo = 2 * w;
  int oy0 = max(0, 2 * (int)iy - 1), oy1 = min(ho - 1, 2 * (int)iy + 2);
  int ox0 = max(0, 2 * (int)ix - 1), ox1 = min(wo - 1, 2 * (int)ix + 2);
  for (uint b = 0; b < B; ++b) {
    __global const float* dc = dy + dy_off + (size_t)b * dy_bs + (size_t)c * ho * wo;
    float acc = 0.f;
    for (int oy = oy0; oy <= oy1; ++oy) {
      float wy = up2_weight(oy, iy, h), row = 0.f;
      for (int ox = ox0; ox <= ox1; ++ox) row += up2_weight(ox, ix, w) * dc[oy * wo + ox];
      acc += wy * row;
    }
    size_t o = dx_off + (size_t)b * dx_bs + ((size_t)c * h + iy) * w + ix;
    dx[o] = accumulate ? dx[o] + acc : acc;
  }
}

// Corner taps of grid_sample (align_corners=True) at normalised (u, v) in a w x h map. Pixel coordinates
// clamp to [-2, size + 1], where every tap is outside the map (zero padding) just as further out; NaN
// goes to -2 (fmax), so the int conversion below is always defined and the taps read nothing.
__attribute__((always_inline)) inline void gs_taps(float u, float v, int w, int h, int* x0, int* y0, float* fx,
                                                     float* fy) {
  float px = fmin(fmax((u + 1.f) * 0.5f * (float)(w - 1), -2.f), (float)w + 1.f);
  float py = fmin(fmax((v + 1.f) * 0.5f * (float)(h - 1), -2.f), (float)h + 1.f);
  float flx = floor(px), fly = floor(py);
  *x0 = (int)flx;
  *y0 = (int)fly;
  *fx = px - flx;
  *fy = py - fly;
}

// out[c][j] = bilinear sample of map[frame_map[j / ppf]] at uv[:, j] for j < n (uv rows: u -> x, v -> y).
// One work-item per point, looping over channels.
__kernel void skirt_nn_grid_sample_forward(__global const float* map, uint m_off, uint C, uint h, uint w,
                                           __global const float* uv, uint uv_off, uint uv_ld,
                                           __global const int* frame_map, uint ppf, __global float* out,
                                           uint o_off, uint o_ld, uint n) {
  uint j = get_global_id(0);
  if (j >= n) return;
  int x0, y0;
  float fx, fy;
  gs_taps(uv[uv_off + j], uv[uv_off + uv_ld + j], w, h, &x0, &y0, &fx, &fy);
  int mi = frame_map[j / ppf];
  float wt[4] = {(1.f - fx) * (1.f - fy), fx * (1.f - fy), (1.f - fx) * fy, fx * fy};
  int idx[4];
  for (int k = 0; k < 4; ++k) {
    int xx = x0 + (k & 1), yy = y0 + (k >> 1);
    bool in = xx >= 0 && xx < (int)w && yy >= 0 && yy < (int)h;
    idx[k] = in ? yy * (int)w + xx : 0;
    if (!in) wt[k] = 0.f;
  }
  __global const float* mb = map + m_off + (size_t)mi * C * h * w;
  for (uint c = 0; c < C; ++c) {
    __global const float* mc = mb + (size_t)c * h * w;
    out[o_off + c * o_ld + j] = wt[0] * mc[idx[0]] + wt[1] * mc[idx[1]] + wt[2] * mc[idx[2]] + wt[3] * mc[idx[3]];
  }
}

// dmap += scatter of dout[c][j] with the forward's bilinear weights (no gradient to uv).
__kernel void skirt_nn_grid_sample_backward(__global float* dmap, uint m_off, uint C, uint h, uint w,
                                            __global const float* uv, uint uv_off, uint uv_ld,
                                            __global const int* frame_map, uint ppf, __global const float* dout,
                                            uint o_off, uint o_ld, uint n) {
  uint j = get_global_id(0);
  if (j >= n) return;
  int x0, y0;
  float fx, fy;
  gs_taps(uv[uv_off + j], uv[uv_off + uv_ld + j], w, h, &x0, &y0, &fx, &fy);
  int mi = frame_map[j / ppf];
  float wt[4] = {(1.f - fx) * (1.f - fy), fx * (1.f - fy), (1.f - fx) * fy, fx * fy};
  __global float* mb = dmap + m_off + (size_t)mi * C * h * w;
  for (int k = 0; k < 4; ++k) {
    int xx = x0 + (k & 1), yy = y0 + (k >> 1);
    if (xx < 0 || xx >= (int)w || yy < 0 || yy >= (int)h || wt[k] == 0.f) continue;
    for (uint c = 0; c < C; ++c) {
      float g = dout[o_off + c * o_ld + j] * wt[k];
      if (g != 0.f) skirt_atomic_add_f(mb + (size_t)c * h * w + yy * w + xx, g);
    }
  }
}
