// field_bench.cl: a STREAM triad (a = b + s * c) for bench/bench_field.cpp, so the smoother's passes can
// be set against the device's memory bandwidth measured in the same run.
__kernel void skirt_field_triad(__global float* a, __global const float* b, __global const float* c, const float s,
                                const int n) {
  const int i = get_global_id(0);
  SKIRT_GUARD(i, n);
  a[i] = b[i] + s * c[i];
}
