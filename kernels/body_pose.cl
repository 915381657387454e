// body_pose.cl: per-vertex posing of a body model for a batch of frames (host code in
// lib/body/posing.cpp). Pose blend shapes, then linear blend skinning of vertices and normals with
// T' = sum_j w_j A_j; A_j come from host forward kinematics as 3x4 row-major blocks (translation included).

// One work-item per (vertex v = dim 0, frame f = dim 1).
//   shaped:   V*3 template + shape blend shapes (shared by the batch)
//   rest_n:   V*3 unit rest normals of the shaped template
//   posedirs: V*3*P pose blend shapes [v][xyz][p] (unused when P == 0)
//   feat:     F*P pose features, flattened (R_j - I) for j >= 1
//   weights:  V*J skinning weights
//   A:        F*J*12 joint transforms (3x4, row-major)
//   out_v, out_n: F*V*3 posed vertices and unit normals
__kernel void skirt_body_pose_skin(const int V, const int J, const int P, const int F,
                                   __global const float* shaped, __global const float* rest_n,
                                   __global const float* posedirs, __global const float* feat,
                                   __global const float* weights, __global const float* A,
                                   __global float* out_v, __global float* out_n) {
  const int v = get_global_id(0);
  const int f = get_global_id(1);
  if (v >= V || f >= F) return;
  float x = shaped[v * 3 + 0], y = shaped[v * 3 + 1], z = shaped[v * 3 + 2];
  if (P > 0) {
    __global const float* d = posedirs + (size_t)v * 3 * P;
    __global const float* pf = feat + (size_t)f * P;
    float dx = 0.f, dy = 0.f, dz = 0.f;
    for (int p = 0; p < P; ++p) {
      const float q = pf[p];
      dx += d[p] * q;
      dy += d[P + p] * q;
      dz += d[2 * P + p] * q;
    }
    x += dx;
    y += dy;
    z += dz;
  }
  // Blend the joint transforms.
  float T[12];
  for (int i = 0; i < 12; ++i) T[i] = 0.f;
  __global const float* w = weights + (size_t)v * J;
  __global const float* Af = A + (size_t)f * J * 12;
  for (int j = 0; j < J; ++j) {
    const float wj = w[j];
    if (wj == 0.f) continue;
    for (int i = 0; i < 12; ++i) T[i] += wj * Af[j * 12 + i];
  }
  const size_t o = ((size_t)f * V + v) * 3;
  out_v[o + 0] = T[0] * x + T[1] * y + T[2] * z + T[3];
  out_v[o + 1] = T[4] * x + T[5] * y + T[6] * z + T[7];
  out_v[o + 2] = T[8] * x + T[9] * y + T[10] * z + T[11];
  // Normals: 3x3 block only, renormalised (no inverse transpose, as the reference).
  const float nx = rest_n[v * 3 + 0], ny = rest_n[v * 3 + 1], nz = rest_n[v * 3 + 2];
  float3 n = (float3)(T[0] * nx + T[1] * ny + T[2] * nz, T[4] * nx + T[5] * ny + T[6] * nz,
                      T[8] * nx + T[9] * ny + T[10] * nz);
  const float len = length(n);
  if (len > 0.f) n /= len;
  out_n[o + 0] = n.x;
  out_n[o + 1] = n.y;
  out_n[o + 2] = n.z;
}
