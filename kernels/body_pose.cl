// body_pose.cl: per-vertex posing of a body model for a batch of frames (host code in
// lib/body/posing.cpp). Pose blend shapes, then linear blend skinning of vertices and normals with
// T' = sum_j w_j A_j; A_j come from host forward kinematics as 3x4 row-major blocks (translation included).

// One work-item per (vertex v = dim 0, group g of 4 frames = dim 1); the pose blend shapes of the 4
// frames are accumulated as float4 so posedirs are read once per group.
//   shaped:   V*3 template + shape blend shapes (shared by the batch)
//   rest_n:   V*3 unit rest normals of the shaped template
//   posedirs: P*3*V pose blend shapes, transposed to [p][xyz][v] so neighbouring work-items read
//             neighbouring floats (unused when P == 0)
//   feat:     ceil(F/4)*P*4 pose features [g][p][frame in group] (flattened (R_j - I), j >= 1; 0-padded)
//   weights:  J*V skinning weights, transposed to [j][v] for the same reason
//   A:        F*J*12 joint transforms (3x4, row-major)
//   out_v, out_n: F*V*3 posed vertices and unit normals
//   out_rest: F*V*3 zero-pose vertices with shape and pose blend shapes (L_reproj's b-hat), when want_rest
__kernel void skirt_body_pose_skin(const int V, const int J, const int P, const int F, __global const float* shaped,
                                   __global const float* rest_n, __global const float* posedirs,
                                   __global const float* feat, __global const float* weights, __global const float* A,
                                   __global float* out_v, __global float* out_n, const int want_rest,
                                   __global float* out_rest) {
  const int v = get_global_id(0);
  const int g = get_global_id(1);
  if (v >= V || g * 4 >= F) return;
  float4 dx = (float4)(0.f), dy = (float4)(0.f), dz = (float4)(0.f);
  __global const float* fg = feat + (size_t)g * P * 4;
  for (int p = 0; p < P; ++p) {
    __global const float* d = posedirs + (size_t)p * 3 * V + v;
    const float4 q = vload4(p, fg);
    dx += d[0] * q;
    dy += d[V] * q;
    dz += d[2 * V] * q;
  }
  const float ddx[4] = {dx.x, dx.y, dx.z, dx.w}, ddy[4] = {dy.x, dy.y, dy.z, dy.w}, ddz[4] = {dz.x, dz.y, dz.z, dz.w};
  const float nx = rest_n[v * 3 + 0], ny = rest_n[v * 3 + 1], nz = rest_n[v * 3 + 2];
  const int nf = min(4, F - g * 4);
  for (int k = 0; k < nf; ++k) {
    const int f = g * 4 + k;
    const float x = shaped[v * 3 + 0] + ddx[k], y = shaped[v * 3 + 1] + ddy[k], z = shaped[v * 3 + 2] + ddz[k];
    // Blend the joint transforms.
    float T[12];
    for (int i = 0; i < 12; ++i) T[i] = 0.f;
    __global const float* Af = A + (size_t)f * J * 12;
    for (int j = 0; j < J; ++j) {
      const float wj = weights[(size_t)j * V + v];
      if (wj == 0.f) continue;
      for (int i = 0; i < 12; ++i) T[i] += wj * Af[j * 12 + i];
    }
    const size_t o = ((size_t)f * V + v) * 3;
    if (want_rest) {
      out_rest[o + 0] = x;
      out_rest[o + 1] = y;
      out_rest[o + 2] = z;
    }
    out_v[o + 0] = T[0] * x + T[1] * y + T[2] * z + T[3];
    out_v[o + 1] = T[4] * x + T[5] * y + T[6] * z + T[7];
    out_v[o + 2] = T[8] * x + T[9] * y + T[10] * z + T[11];
    // Normals: 3x3 block only, renormalised (no inverse transpose, as the reference).
    float3 n = (float3)(T[0] * nx + T[1] * ny + T[2] * nz, T[4] * nx + T[5] * ny + T[6] * nz,
                        T[8] * nx + T[9] * ny + T[10] * nz);
    const float len = length(n);
    if (len > 0.f) n /= len;
    out_n[o + 0] = n.x;
    out_n[o + 1] = n.y;
    out_n[o + 2] = n.z;
  }
}
