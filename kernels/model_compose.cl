// model_compose.cl: SkiRT's composition of clothed points from blended joint transforms (method.md
// §3, Eqs. 1-3, 7), forward and backward, and the bridge between the network layout (channel-first
// [C][ld], point j = f*Q + i) and the geometry layout (frame-major [f][C][gpad]).
//   T'_i = sum_k w_ik A_fk (3x4),  R'_i its 3x3 block (not re-orthonormalised)
//   x_i = T'_i [xhat_i; 1] + s R'_i r_i        n_i = normalize(R'_i nh_i)
//   disp_i = s R'_i r_i                           (for the displacement regulariser)
//   e_i = T'_i [bhat_i; 1] - b_i                  (the reprojection residual, when REPROJ)
// Strided inputs are addressed ptr[f*fs + c*cs + i], so fixed per-query data (fs = 0) and per-frame
// data share one kernel. A is [frames][J][12], row-major 3x4.

#define IDX(fs, cs, f, c, i) ((f) * (fs) + (c) * (cs) + (i))

// Blends the 3x4 transforms of frame f with weights w (J entries at stride w_cs).
inline void blend(__global const float* A, const uint J, const uint f, __global const float* w, const uint w_off,
                  const uint w_cs, float T[12]) {
  for (uint e = 0; e < 12; ++e) T[e] = 0.0f;
  __global const float* Af = A + f * J * 12;
  for (uint k = 0; k < J; ++k) {
    const float wk = w[w_off + k * w_cs];
    for (uint e = 0; e < 12; ++e) T[e] = mad(wk, Af[k * 12 + e], T[e]);
  }
}

__kernel void skirt_model_compose_forward(
    const uint Q, const uint frames, const uint J, const float s, __global const float* A,
    __global const float* w, const uint w_fs, const uint w_cs,
    __global const float* base, const uint base_fs, const uint base_cs,
    __global const float* r, __global const float* nh, const uint ld,
    __global const float* bhat, const uint bhat_fs, const uint bhat_cs,
    __global const float* b, const uint b_fs, const uint b_cs, const int reproj,
    const uint gpad, __global float* x, __global float* n, __global float* disp, __global float* e,
    __global float* w_geo, const int copy_w) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= Q || f >= frames) return;
  float T[12];
  blend(A, J, f, w, IDX(w_fs, 0, f, 0, i), w_cs, T);
  const uint j = f * Q + i;
  float xh[3], rr[3], nn[3];
  for (uint c = 0; c < 3; ++c) {
    xh[c] = base[IDX(base_fs, base_cs, f, c, i)];
    rr[c] = r[c * ld + j];
    nn[c] = nh[c * ld + j];
  }
  float u[3], len2 = 0.0f;
  for (uint a = 0; a < 3; ++a) {
    const float* Ta = T + 4 * a;
    const float d = s * (Ta[0] * rr[0] + Ta[1] * rr[1] + Ta[2] * rr[2]);
    const float p = Ta[0] * xh[0] + Ta[1] * xh[1] + Ta[2] * xh[2] + Ta[3];
    const uint g = IDX(3 * gpad, gpad, f, a, i);
    x[g] = p + d;
    disp[g] = d;
    u[a] = Ta[0] * nn[0] + Ta[1] * nn[1] + Ta[2] * nn[2];
    len2 += u[a] * u[a];
  }
  const float inv = rsqrt(fmax(len2, 1e-20f));
  for (uint a = 0; a < 3; ++a) n[IDX(3 * gpad, gpad, f, a, i)] = u[a] * inv;
  if (reproj) {
    for (uint a = 0; a < 3; ++a) {
      const float* Ta = T + 4 * a;
      float p = Ta[3];
      for (uint c = 0; c < 3; ++c) p = mad(Ta[c], bhat[IDX(bhat_fs, bhat_cs, f, c, i)], p);
      e[IDX(3 * gpad, gpad, f, a, i)] = p - b[IDX(b_fs, b_cs, f, a, i)];
    }
  }
  if (copy_w)
    for (uint k = 0; k < J; ++k) w_geo[IDX(J * gpad, gpad, f, k, i)] = w[IDX(w_fs, w_cs, f, k, i)];
}

// Gradients from the geometry side (dx, dn, ddisp, de, dw_geo; absent ones flagged off) to the
// decoder outputs dr, dnh ([3][ld], overwritten) and, with want_dw, the weights dw ([J][ld]).
__kernel void skirt_model_compose_backward(
    const uint Q, const uint frames, const uint J, const float s, __global const float* A,
    __global const float* w, const uint w_fs, const uint w_cs,
    __global const float* base, const uint base_fs, const uint base_cs,
    __global const float* r, __global const float* nh, const uint ld,
    __global const float* bhat, const uint bhat_fs, const uint bhat_cs, const int reproj,
    const uint gpad, __global const float* dx, __global const float* dn, __global const float* ddisp,
    __global const float* de, __global const float* dw_geo, const int have_dw_geo,
    __global float* dr, __global float* dnh, __global float* dw, const int want_dw) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= Q || f >= frames) return;
  float T[12];
  blend(A, J, f, w, IDX(w_fs, 0, f, 0, i), w_cs, T);
  const uint j = f * Q + i;
  float xh[3], rr[3], nn[3], gx[3], gn[3], gd[3], ge[3] = {0.0f, 0.0f, 0.0f}, bh[3] = {0.0f, 0.0f, 0.0f};
  for (uint c = 0; c < 3; ++c) {
    xh[c] = base[IDX(base_fs, base_cs, f, c, i)];
    rr[c] = r[c * ld + j];
    nn[c] = nh[c * ld + j];
    const uint g = IDX(3 * gpad, gpad, f, c, i);
    gx[c] = dx[g];
    gn[c] = dn[g];
    gd[c] = ddisp[g];
    if (reproj) {
      ge[c] = de[g];
      bh[c] = bhat[IDX(bhat_fs, bhat_cs, f, c, i)];
    }
  }
  // Normal: n = u / |u|, u = R' nh  =>  du = (dn - n (n . dn)) / |u|.
  float u[3], len2 = 0.0f;
  for (uint a = 0; a < 3; ++a) {
    u[a] = T[4 * a] * nn[0] + T[4 * a + 1] * nn[1] + T[4 * a + 2] * nn[2];
    len2 += u[a] * u[a];
  }
  const float inv = rsqrt(fmax(len2, 1e-20f));
  const float ndn = (u[0] * gn[0] + u[1] * gn[1] + u[2] * gn[2]) * inv;
  float du[3];
  for (uint a = 0; a < 3; ++a) du[a] = (gn[a] - u[a] * inv * ndn) * inv;
  // Residual: x and disp both carry s R' r.
  float gxd[3];
  for (uint a = 0; a < 3; ++a) gxd[a] = gx[a] + gd[a];
  for (uint c = 0; c < 3; ++c) {
    dr[c * ld + j] = s * (T[c] * gxd[0] + T[4 + c] * gxd[1] + T[8 + c] * gxd[2]);
    dnh[c * ld + j] = T[c] * du[0] + T[4 + c] * du[1] + T[8 + c] * du[2];
  }
  if (!want_dw) return;
  // dT'[a][c] = dx_a (xhat + s r)_c + ddisp_a s r_c + du_a nh_c + de_a bhat_c;  dT'[a][3] = dx_a + de_a.
  float G[12];
  for (uint a = 0; a < 3; ++a) {
    for (uint c = 0; c < 3; ++c)
      G[4 * a + c] = gx[a] * (xh[c] + s * rr[c]) + gd[a] * s * rr[c] + du[a] * nn[c] + ge[a] * bh[c];
    G[4 * a + 3] = gx[a] + ge[a];
  }
  __global const float* Af = A + f * J * 12;
  for (uint k = 0; k < J; ++k) {
    float acc = have_dw_geo ? dw_geo[IDX(J * gpad, gpad, f, k, i)] : 0.0f;
    for (uint e = 0; e < 12; ++e) acc = mad(G[e], Af[k * 12 + e], acc);
    dw[k * ld + j] = acc;
  }
}

// Copies a [C][ld] network-layout field into the geometry layout [f][C][gpad] (the scans' normals
// and similar fields do not need it; used for per-query constants such as the field's weights).
__kernel void skirt_model_to_geometry(const uint Q, const uint frames, const uint C, __global const float* src,
                                      const uint src_fs, const uint src_cs, const uint gpad, __global float* dst) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= Q || f >= frames) return;
  for (uint c = 0; c < C; ++c) dst[IDX(C * gpad, gpad, f, c, i)] = src[IDX(src_fs, src_cs, f, c, i)];
}

// dst[dst_off + (f*Q + i)*C + c] = src(f, c, i): a field interleaved per point ([f][Q][C]), the layout
// callers' vertex buffers use (animation straight into a host engine's cl_mem).
__kernel void skirt_model_to_interleaved(const uint Q, const uint frames, const uint C, __global const float* src,
                                         const uint src_fs, const uint src_cs, const uint dst_off,
                                         __global float* dst) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= Q || f >= frames) return;
  for (uint c = 0; c < C; ++c) dst[dst_off + (f * Q + i) * C + c] = src[IDX(src_fs, src_cs, f, c, i)];
}

// dst[c][f*Q + i] = src[f*src_fs + c*src_cs + i]: per-query constants replicated into a merged
// network-layout tensor (rows [row0, row0 + C) of a [*][ld] buffer).
// With log_floor > 0 each value is stored as log(max(v, log_floor)) (the LBS network's prior logits).
__kernel void skirt_model_to_network(const uint Q, const uint frames, const uint C, __global const float* src,
                                     const uint src_fs, const uint src_cs, const uint ld, const uint row0,
                                     __global float* dst, const float log_floor) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= Q || f >= frames) return;
  for (uint c = 0; c < C; ++c) {
    const float v = src[IDX(src_fs, src_cs, f, c, i)];
    dst[(row0 + c) * ld + f * Q + i] = log_floor > 0.f ? log(fmax(v, log_floor)) : v;
  }
}

// w[f*gpad + i] (i < Q) = lambda(f, i) (1 without has_lambda) where the base point lies within
// sqrt(max_d2) of its canonical body point, else 0: L_reproj's weights only where the clothing is close
// to the body (loss.reproj_offset), the adaptive lambda kept there. With has_gated, only queries with
// gated[i] != 0 are gated (loss.reproj_offset_legs: the legs'); the others keep lambda.
__kernel void skirt_model_offset_gate(const uint Q, const uint frames, __global const float* base, const uint base_fs,
                                      const uint base_cs, __global const float* bhat, const uint bhat_fs,
                                      const uint bhat_cs, const float max_d2, __global const float* lambda,
                                      const int has_lambda, __global const float* gated, const int has_gated,
                                      const uint gpad, __global float* w) {
  const uint i = get_global_id(0), f = get_global_id(1);
  if (i >= Q || f >= frames) return;
  float d2 = 0.0f;
  for (uint c = 0; c < 3; ++c) {
    const float d = base[IDX(base_fs, base_cs, f, c, i)] - bhat[IDX(bhat_fs, bhat_cs, f, c, i)];
    d2 += d * d;
  }
  const float l = has_lambda ? lambda[f * gpad + i] : 1.0f;
  const int exempt = has_gated && gated[i] == 0.0f;
  w[f * gpad + i] = (exempt || d2 <= max_d2) ? l : 0.0f;
}

// grads[off + i] += scale * params[off + i] for i < n: the gradient of scale/2 * sum z^2 (latent L2).
__kernel void skirt_model_l2_grad(__global const float* params, __global float* grads, const uint off, const uint n,
                                  const float scale) {
  const uint i = get_global_id(0);
  SKIRT_GUARD(i, n);
  grads[off + i] = mad(scale, params[off + i], grads[off + i]);
}

// dw[k][j] = scale * (w[k][j] - t[k][j]) for j < n, k < J ([J][ld] network layout): the gradient of
// scale/2 * sum (w - t)^2, used by the LBS network's warm-up towards the pre-diffused field.
__kernel void skirt_model_mse_grad(__global const float* w, __global const float* t, __global float* dw, const uint n,
                                   const uint ld, const uint J, const float scale) {
  const uint j = get_global_id(0);
  SKIRT_GUARD(j, n);
  for (uint k = 0; k < J; ++k) dw[k * ld + j] = scale * (w[k * ld + j] - t[k * ld + j]);
}
