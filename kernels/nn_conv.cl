// nn_conv.cl: direct 2-D convolution on NCHW maps (square kernel KS, stride S, zero padding P, no
// dilation), as three kernels that also serve ConvTranspose2d: a transposed conv's forward is the
// conv's data-backward and its data-backward is the conv's forward, with the same weight indexing
// W[co][ci][ky][kx] read as W_T[in][out][ky][kx]. Maps are views: element (b, c, y, x) of a view is
// at off + b*bs + (c*H + y)*W + x, so outputs can land inside a channel-concatenated buffer.
// Also: per-channel bias add and bias gradient on maps.

// y[b][co][oy][ox] = sum_{ci,ky,kx} w[co][ci][ky][kx] x[b][ci][oy*S-P+ky][ox*S-P+kx]; launch (Ho*Wo, Co, B).
__kernel void skirt_nn_conv_forward(__global const float* x, uint x_off, uint x_bs, uint ci_n, uint hi, uint wi,
                                    __global const float* w, uint w_off, __global float* y, uint y_off, uint y_bs,
                                    uint co_n, uint ho, uint wo, uint B, int ks, int st, int pd, int accumulate) {
  uint o = get_global_id(0), co = get_global_id(1), b = get_global_id(2);
  if (o >= ho * wo || co >= co_n || b >= B) return;
  int oy = o / wo, ox = o % wo;
  __global const float* wc = w + w_off + (size_t)co * ci_n * ks * ks;
  __global const float* xb = x + x_off + (size_t)b * x_bs;
  float acc = 0.f;
  for (uint ci = 0; ci < ci_n; ++ci) {
    __global const float* xc = xb + (size_t)ci * hi * wi;
    __global const float* wk = wc + ci * ks * ks;
    for (int ky = 0; ky < ks; ++ky) {
      int iy = oy * st - pd + ky;
      if (iy < 0 || iy >= (int)hi) continue;
      for (int kx = 0; kx < ks; ++kx) {
        int ix = ox * st - pd + kx;
        if (ix < 0 || ix >= (int)wi) continue;
        acc += wk[ky * ks + kx] * xc[iy * wi + ix];
      }
    }
  }
  uint yi = y_off + b * y_bs + co * ho * wo + o;
  y[yi] = accumulate ? y[yi] + acc : acc;
}

// dx[b][ci][iy][ix] (+)= sum over (co, ky, kx) with iy = oy*S-P+ky of w[co][ci][ky][kx] dy[b][co][oy][ox];
// launch (Hi*Wi, Ci, B).
__kernel void skirt_nn_conv_backward_data(__global const float* dy, uint dy_off, uint dy_bs, uint co_n, uint ho,
                                          uint wo, __global const float* w, uint w_off, __global float* dx,
                                          uint dx_off, uint dx_bs, uint ci_n, uint hi, uint wi, uint B, int ks,
                                          int st, int pd, int accumulate) {
  uint i = get_global_id(0), ci = get_global_id(1), b = get_global_id(2);
  if (i >= hi * wi || ci >= ci_n || b >= B) return;
  int iy = i / wi, ix = i % wi;
  __global const float* db = dy + dy_off + (size_t)b * dy_bs;
  float acc = 0.f;
  for (int ky = 0; ky < ks; ++ky) {
    int ty = iy + pd - ky;
    if (ty < 0 || ty % st != 0) continue;
    int oy = ty / st;
    if (oy >= (int)ho) continue;
    for (int kx = 0; kx < ks; ++kx) {
      int tx = ix + pd - kx;
      if (tx < 0 || tx % st != 0) continue;
      int ox = tx / st;
      if (ox >= (int)wo) continue;
      __global const float* wk = w + w_off + ((size_t)ci * ks + ky) * ks + kx;
      __global const float* dk = db + oy * wo + ox;
      for (uint co = 0; co < co_n; ++co) acc += wk[(size_t)co * ci_n * ks * ks] * dk[(size_t)co * ho * wo];
    }
  }
  uint xi = dx_off + b * dx_bs + ci * hi * wi + i;
  dx[xi] = accumulate ? dx[xi] + acc : acc;
}

// dw[co][ci][ky][kx] += sum_{b,oy,ox} dy[b][co][oy][ox] x[b][ci][oy*S-P+ky][ox*S-P+kx]; launch (KS*KS, Ci, Co).
__kernel void skirt_nn_conv_backward_weight(__global const float* x, uint x_off, uint x_bs, uint ci_n, uint hi,
                                            uint wi, __global const float* dy, uint dy_off, uint dy_bs, uint co_n,
                                            uint ho, uint wo, uint B, __global float* dw, uint dw_off, int ks,
                                            int st, int pd) {
  uint k = get_global_id(0), ci = get_global_id(1), co = get_global_id(2);
  if (k >= (uint)(ks * ks) || ci >= ci_n || co >= co_n) return;
  int ky = k / ks, kx = k % ks;
  // Output rows/columns whose tap lands inside the input.
  // (ceil for the lower bound; the upper numerator may be negative, where C division truncates.)
  int ny = (int)hi - 1 + pd - ky, nx = (int)wi - 1 + pd - kx;
  int oy0 = max(0, (pd - ky + st - 1) / st), oy1 = ny < 0 ? 0 : min((int)ho, ny / st + 1);
  int ox0 = max(0, (pd - kx + st - 1) / st), ox1 = nx < 0 ? 0 : min((int)wo, nx / st + 1);
  float acc = 0.f;
  for (uint b = 0; b < B; ++b) {
    __global const float* xc = x + x_off + (size_t)b * x_bs + (size_t)ci * hi * wi;
    __global const float* dc = dy + dy_off + (size_t)b * dy_bs + (size_t)co * ho * wo;
    for (int oy = oy0; oy < oy1; ++oy) {
      int iy = oy * st - pd + ky;
      for (int ox = ox0; ox < ox1; ++ox) acc += dc[oy * wo + ox] * xc[iy * wi + ox * st - pd + kx];
    }
  }
  dw[dw_off + ((size_t)co * ci_n + ci) * ks * ks + k] += acc;
}

// y[b][c][i] += bias[c]; launch (H*W, C, B).
__kernel void skirt_nn_map_bias_add(__global float* y, uint y_off, uint y_bs, uint hw, uint C, uint B,
                                    __global const float* bias, uint b_off) {
  uint i = get_global_id(0), c = get_global_id(1), b = get_global_id(2);
  if (i >= hw || c >= C || b >= B) return;
  y[y_off + b * y_bs + c * hw + i] += bias[b_off + c];
}

// grad[c] += sum_{b,i} dy[b][c][i]; one work-group per channel (power-of-two local size).
__kernel void skirt_nn_map_bias_grad(__global const float* dy, uint dy_off, uint dy_bs, uint hw, uint B,
                                     __global float* grad, uint g_off, __local float* scratch) {
  uint c = get_group_id(0), lid = get_local_id(0), ls = get_local_size(0);
  float s = 0.f;
  uint chunk = (hw + ls - 1) / ls, i0 = min(hw, lid * chunk), i1 = min(hw, i0 + chunk);  // contiguous per work-item
  for (uint b = 0; b < B; ++b) {
    __global const float* d = dy + dy_off + (size_t)b * dy_bs + (size_t)c * hw;
    for (uint i = i0; i < i1; ++i) s += d[i];
  }
  scratch[lid] = s;
  barrier(CLK_LOCAL_MEM_FENCE);
  for (uint h = ls / 2; h > 0; h >>= 1) {
    if (lid < h) scratch[lid] += scratch[lid + h];
    barrier(CLK_LOCAL_MEM_FENCE);
  }
  if (lid == 0) grad[g_off + c] += scratch[0];
}
