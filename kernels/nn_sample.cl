// nn_sample.cl: resampling ops on NCHW maps: bilinear x2 upsampling (PyTorch nn.Upsample, bilinear,
// align_corners=False) forward and backward (gather form, no atomics), and bilinear sampling of a
// map at per-point UVs (grid_sample, align_corners=True, zero padding) into channel-first point
// features, with its backward to the map (a gather over a texel -> point plan built once per set of UVs
// from the taps written by skirt_nn_grid_sample_taps).

// The x2 stencil of align_corners=False (source (o + 0.5) / 2 - 0.5, clamped at 0) in closed form: output 2i reads 0.75 x[i] + 0.25 x[i-1], output
// 2i+1 reads 0.75 x[i] + 0.25 x[i+1], the outside tap clamped to the border (so the border outputs
// copy it). Both kernels below take one row per work-item: per-element work-items with up2_weight's
// 16 tap tests ran the backward at a few hundred MB/s.

// y (2H x 2W) = upsample(x); launch (2H, C), local (1, 1): output row oy of channel c in every frame.
__kernel void skirt_nn_upsample2_forward(__global const float* x, uint x_off, uint x_bs, uint h, uint w,
                                         __global float* y, uint y_off, uint y_bs, uint C, uint B) {
  uint oy = get_global_id(0), c = get_global_id(1);
  if (oy >= 2 * h || c >= C) return;
  const int i = oy / 2, j = (oy & 1) ? min(i + 1, (int)h - 1) : max(i - 1, 0);
  const uint wo = 2 * w;
  for (uint b = 0; b < B; ++b) {
    __global const float* xa = x + x_off + (size_t)b * x_bs + ((size_t)c * h + i) * w;
    __global const float* xb = x + x_off + (size_t)b * x_bs + ((size_t)c * h + j) * w;
    __global float* yr = y + y_off + (size_t)b * y_bs + ((size_t)c * 2 * h + oy) * wo;
    for (int ix = 0; ix < (int)w; ++ix) {
      const int l = max(ix - 1, 0), r = min(ix + 1, (int)w - 1);
      const float vm = 0.75f * xa[ix] + 0.25f * xb[ix];
      const float vl = 0.75f * xa[l] + 0.25f * xb[l], vr = 0.75f * xa[r] + 0.25f * xb[r];
      yr[2 * ix] = 0.75f * vm + 0.25f * vl;
      yr[2 * ix + 1] = 0.75f * vm + 0.25f * vr;
    }
  }
}

// The adjoint along one axis at input index i of n: output weights of 2i-1, 2i, 2i+1, 2i+2.
__attribute__((always_inline)) inline float4 up2_adjoint_weights(int i, int n) {
  return (float4)(i >= 1 ? 0.25f : 0.f, i == 0 ? 1.f : 0.75f, i == n - 1 ? 1.f : 0.75f, i <= n - 2 ? 0.25f : 0.f);
}

// Row of the horizontal adjoint at input column ix of w (d: an output row of 2w).
__attribute__((always_inline)) inline float up2_adjoint_row(__global const float* d, int ix, int w) {
  const float4 k = up2_adjoint_weights(ix, w);
  return k.x * d[max(2 * ix - 1, 0)] + k.y * d[2 * ix] + k.z * d[2 * ix + 1] + k.w * d[min(2 * ix + 2, 2 * w - 1)];
}

// dx[iy][ix] (+)= sum over the output pixels 2i-1 .. 2i+2 per axis that read it; launch (H, C), local
// (1, 1): input row iy of channel c in every frame.
__kernel void skirt_nn_upsample2_backward(__global const float* dy, uint dy_off, uint dy_bs, __global float* dx,
                                          uint dx_off, uint dx_bs, uint h, uint w, uint C, uint B, int accumulate) {
  uint iy = get_global_id(0), c = get_global_id(1);
  if (iy >= h || c >= C) return;
  const uint wo = 2 * w;
  const float4 kv = up2_adjoint_weights(iy, h);
  const int r0 = max(2 * (int)iy - 1, 0), r3 = min(2 * (int)iy + 2, 2 * (int)h - 1);
  for (uint b = 0; b < B; ++b) {
    __global const float* dc = dy + dy_off + (size_t)b * dy_bs + (size_t)c * 2 * h * wo;
    __global const float *d0 = dc + (size_t)r0 * wo, *d1 = dc + (size_t)(2 * iy) * wo,
                         *d2 = dc + (size_t)(2 * iy + 1) * wo, *d3 = dc + (size_t)r3 * wo;
    __global float* xr = dx + dx_off + (size_t)b * dx_bs + ((size_t)c * h + iy) * w;
    for (int ix = 0; ix < (int)w; ++ix) {
      const float acc = kv.x * up2_adjoint_row(d0, ix, w) + kv.y * up2_adjoint_row(d1, ix, w) +
                        kv.z * up2_adjoint_row(d2, ix, w) + kv.w * up2_adjoint_row(d3, ix, w);
      xr[ix] = accumulate ? xr[ix] + acc : acc;
    }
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

// The four taps of every point j < n, as the forward reads them: key[4j + k] = map * h*w + texel of
// corner k (x0 + (k & 1), y0 + (k >> 1)) and its bilinear weight, or key -1 for a tap outside the map or
// of weight 0. The host sorts them by key into the gather plan below. Launch (n).
__kernel void skirt_nn_grid_sample_taps(__global const float* uv, uint uv_ld, __global const int* frame_map, uint ppf,
                                        uint w, uint h, uint n, __global int* key, __global float* weight) {
  uint j = get_global_id(0);
  if (j >= n) return;
  int x0, y0;
  float fx, fy;
  gs_taps(uv[j], uv[uv_ld + j], w, h, &x0, &y0, &fx, &fy);
  const float wt[4] = {(1.f - fx) * (1.f - fy), fx * (1.f - fy), (1.f - fx) * fy, fx * fy};
  const int base = frame_map[j / ppf] * (int)(h * w);
  for (int k = 0; k < 4; ++k) {
    const int xx = x0 + (k & 1), yy = y0 + (k >> 1);
    const bool in = xx >= 0 && xx < (int)w && yy >= 0 && yy < (int)h && wt[k] != 0.f;
    key[4 * j + k] = in ? base + yy * (int)w + xx : -1;
    weight[4 * j + k] = in ? wt[k] : 0.f;
  }
}

// dmap += the adjoint of the sampling, gathered (no gradient to uv): work-item (key, cb), key = map *
// hw + texel, sums weight[e] * dout[c][point[e]] over the plan's entries e in [start[key], start[key+1])
// for the GS_CB channels of block cb. Launch (keys, ceil(C / GS_CB)).
#define GS_CB 16
__kernel void skirt_nn_grid_sample_gather(__global float* dmap, uint m_off, uint C, uint hw, uint keys,
                                          __global const int* start, __global const int* point,
                                          __global const float* weight, __global const float* dout, uint o_off,
                                          uint o_ld) {
  uint key = get_global_id(0), c0 = get_global_id(1) * GS_CB;
  if (key >= keys || c0 >= C) return;
  const int e0 = start[key], e1 = start[key + 1];
  if (e0 == e1) return;
  const uint cn = min((uint)GS_CB, C - c0);
  float acc[GS_CB];
  for (int q = 0; q < GS_CB; ++q) acc[q] = 0.f;
  __global const float* d = dout + o_off + (size_t)c0 * o_ld;
  for (int e = e0; e < e1; ++e) {
    const int j = point[e];
    const float wt = weight[e];
    for (uint q = 0; q < cn; ++q) acc[q] += wt * d[(size_t)q * o_ld + j];
  }
  const uint mi = key / hw, t = key - mi * hw;
  __global float* out = dmap + m_off + ((size_t)mi * C + c0) * hw + t;
  for (uint q = 0; q < cn; ++q) out[(size_t)q * hw] += acc[q];
}
