// body_posmap.cl: UV-space rasterisation of a body's atlas and barycentric interpolation of per-vertex
// attributes (host code and conventions in lib/body/posmap.hpp/.cpp). Coverage uses exact 64-bit
// fixed-point edge functions (8 subpixel bits), inclusive edges, lowest face id wins.

#define SKIRT_UV_SUB 256

long skirt_body_edge(long ax, long ay, long bx, long by, long px, long py) {
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

long skirt_body_floor_div(long a, long b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// One work-item per face: marks every pixel whose centre the face's UV triangle covers.
//   uv: T*2 fixed-point pixel coordinates (x = column, y = row, 256 steps per pixel)
//   tri: F*3 uv indices; face: R*R ints initialised to INT_MAX, atomic_min'd with the face id
__kernel void skirt_body_posmap_raster(const int F, const int R, __global const int* uv, __global const int* tri,
                                       volatile __global int* face) {
  const int f = get_global_id(0);
  if (f >= F) return;
  const int i0 = tri[f * 3], i1 = tri[f * 3 + 1], i2 = tri[f * 3 + 2];
  const long ax = uv[i0 * 2], ay = uv[i0 * 2 + 1], bx = uv[i1 * 2], by = uv[i1 * 2 + 1];
  const long cx = uv[i2 * 2], cy = uv[i2 * 2 + 1];
  const long area = skirt_body_edge(ax, ay, bx, by, cx, cy);
  if (area == 0) return;
  const long sgn = area > 0 ? 1 : -1;
  const long h = SKIRT_UV_SUB / 2;
  const long c0 = max(0L, -skirt_body_floor_div(-(min(ax, min(bx, cx)) - h), SKIRT_UV_SUB));
  const long c1 = min((long)(R - 1), skirt_body_floor_div(max(ax, max(bx, cx)) - h, SKIRT_UV_SUB));
  const long r0 = max(0L, -skirt_body_floor_div(-(min(ay, min(by, cy)) - h), SKIRT_UV_SUB));
  const long r1 = min((long)(R - 1), skirt_body_floor_div(max(ay, max(by, cy)) - h, SKIRT_UV_SUB));
  for (long r = r0; r <= r1; ++r) {
    for (long c = c0; c <= c1; ++c) {
      const long px = c * SKIRT_UV_SUB + h, py = r * SKIRT_UV_SUB + h;
      if (sgn * skirt_body_edge(bx, by, cx, cy, px, py) < 0) continue;
      if (sgn * skirt_body_edge(cx, cy, ax, ay, px, py) < 0) continue;
      if (sgn * skirt_body_edge(ax, ay, bx, by, px, py) < 0) continue;
      atomic_min(&face[r * R + c], f);
    }
  }
}

// One work-item per pixel: the winning face's barycentrics at the pixel centre (INT_MAX -> -1).
__kernel void skirt_body_posmap_bary(const int R, __global const int* uv, __global const int* tri,
                                     __global int* face, __global float* bary) {
  const int p = get_global_id(0);
  if (p >= R * R) return;
  const int f = face[p];
  if (f == INT_MAX) {
    face[p] = -1;
    bary[p * 3] = bary[p * 3 + 1] = bary[p * 3 + 2] = 0.f;
    return;
  }
  const int i0 = tri[f * 3], i1 = tri[f * 3 + 1], i2 = tri[f * 3 + 2];
  const long ax = uv[i0 * 2], ay = uv[i0 * 2 + 1], bx = uv[i1 * 2], by = uv[i1 * 2 + 1];
  const long cx = uv[i2 * 2], cy = uv[i2 * 2 + 1];
  long area = skirt_body_edge(ax, ay, bx, by, cx, cy);
  const long sgn = area > 0 ? 1 : -1;
  area *= sgn;
  const long px = (p % R) * SKIRT_UV_SUB + SKIRT_UV_SUB / 2, py = (p / R) * SKIRT_UV_SUB + SKIRT_UV_SUB / 2;
  const float fa = (float)area;
  bary[p * 3 + 0] = (float)(sgn * skirt_body_edge(bx, by, cx, cy, px, py)) / fa;
  bary[p * 3 + 1] = (float)(sgn * skirt_body_edge(cx, cy, ax, ay, px, py)) / fa;
  bary[p * 3 + 2] = (float)(sgn * skirt_body_edge(ax, ay, bx, by, px, py)) / fa;
}

// One work-item per (point n = dim 0, frame f = dim 1): out = sum_k bary_k * attr[f][faces[face][k]][:],
// zeros where face < 0, optionally renormalised (normals).
//   attr: per-vertex attributes, C per vertex, attr_fs floats between frames (0 = shared by all frames)
//   out[f*out_fs + n*out_ps + c*out_cs]
__kernel void skirt_body_posmap_interp(const int N, const int C, const int frames, __global const int* faces,
                                       __global const int* point_face, __global const float* point_bary,
                                       __global const float* attr, const int attr_fs, __global float* out,
                                       const int out_fs, const int out_ps, const int out_cs, const int normalize) {
  const int n = get_global_id(0);
  const int f = get_global_id(1);
  if (n >= N || f >= frames) return;
  __global float* o = out + (size_t)f * out_fs + (size_t)n * out_ps;
  const int face = point_face[n];
  if (face < 0) {
    for (int c = 0; c < C; ++c) o[(size_t)c * out_cs] = 0.f;
    return;
  }
  const float b0 = point_bary[n * 3], b1 = point_bary[n * 3 + 1], b2 = point_bary[n * 3 + 2];
  __global const float* a = attr + (size_t)f * attr_fs;
  __global const float* v0 = a + (size_t)faces[face * 3] * C;
  __global const float* v1 = a + (size_t)faces[face * 3 + 1] * C;
  __global const float* v2 = a + (size_t)faces[face * 3 + 2] * C;
  float len2 = 0.f;
  for (int c = 0; c < C; ++c) {
    const float x = b0 * v0[c] + b1 * v1[c] + b2 * v2[c];
    len2 += x * x;
    o[(size_t)c * out_cs] = x;
  }
  if (normalize && len2 > 0.f) {
    const float inv = 1.f / sqrt(len2);
    for (int c = 0; c < C; ++c) o[(size_t)c * out_cs] *= inv;
  }
}
