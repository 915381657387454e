// wgrad.hpp: the one weight-gradient path of the nn room. Every layer's weight gradient is a sum of
// outer products over the contiguous point (or pixel) axis of two channel-first operands:
//   G[i][j] += sum_m P1[i][m] * P2[j][m],   P1 [r1][ld], P2 [r2][ld], G row-major [r1][r2],
// Linear (P1 = input, P2 = output gradient, G = W[in][out]) and the convolutions (P1 = output
// gradient rows, P2 = im2col columns, G = W[co][ci*k*k]) alike. On CPU devices the library GEMM's
// own kernel reads both operands as they are (gemm(A^T, B) with the long axis inner, k-split), except
// over few points (ld <= 512), where P2 is copied point-major and the streaming driver adds the product; elsewhere
// (CLBlast) both are transposed to point-major and padded, so the product runs as CLBlast's fast form,
// then is added into G. Narrow outputs (r2 <= 16, the 256 -> 3 heads) use a direct kernel.
#pragma once

#include <cstddef>

#include "nn/tensor.hpp"

namespace skirt::nn {

// Padding columns [n, ld) of both operands must hold zeros (the tensor invariant).
void outer_accumulate(Runtime& rt, const PointView& p1, const PointView& p2, cl_mem g, size_t g_off);

// Which path outer_accumulate takes for r2 columns ("narrow" or "gemm"); for tests and benchmarks.
const char* outer_accumulate_path(size_t r2);

}  // namespace skirt::nn
