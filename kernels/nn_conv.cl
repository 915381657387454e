// nn_conv.cl: per-channel bias gradient on NCHW map views (element (b, c, i) at off + b*bs + c*hw + i);
// the convolutions themselves are GEMMs over im2col columns (nn_im2col.cl, lib/nn/conv.cpp).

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
  const float total = skirt_group_sum(scratch, s);
  if (lid == 0) grad[g_off + c] += total;
}
