#!/usr/bin/env python3
"""torch_train_step.py: a PyTorch-CPU peer of one skirt fine-stage training step, timed per phase.

What it is: one complete SkiRT fine-stage training step (docs method.md §2-§4), written in plain
PyTorch from the math and from skirt's C++ (lib/nn/unet.cpp, shape_decoder.cpp, lbs_net.cpp,
lib/model/networks.cpp, compose.cpp + kernels/model_compose.cl, stage.cpp, geometry/losses.hpp,
adaptive_weights.*, nn/adam.*, model/config.*), so that skirt's own step (a C++ Google Benchmark)
can be compared phase by phase with what a PyTorch user gets on the same CPU. It is a timing
benchmark: every input is random (fixed seed), but the shapes and the work are those of a real step.

The step, per batch of B frames with Q queries each (N = B*Q points):
  load         copy the batch's frames (posmaps, joint transforms, posed body at the queries, scans
               and scan normals) from a frame store into the step's tensors
  unet_fwd     UnetNoCond7DS over the posmaps [B,3,R,R] -> pose feature maps [B,P,R,R]
  sample_fwd   bilinear grid_sample (align_corners=True) of the pose maps (per frame) and of the
               auto-decoded geometry map z_fine [1,G_f,G,G] (shared) at the query UVs; the decoder
               input pose | geometry | uv | template normal
  lbs_fwd      LBS net: NeRF-PE(uv) | geometry feature -> softmax skinning weights over J joints
  decoder_fwd  ShapeDecoderDeep -> residuals r and normals nh
  compose_fwd  T' = sum_j w_j A_j; x = T'[xhat;1] + s R' r, n = normalize(R' nh), disp = s R' r,
               e = T'[bhat;1] - b (reprojection residual)
  knn          nearest prediction of each scan point, nearest scan point of each prediction (per
               frame), the K=5 self-kNN radii of the predictions and from them the binary
               point-adaptive weights lambda (as skirt's knn phase)
  losses       s2m, m2s point-to-plane, normal L1, L_rgl, L_LBS, L_reproj (lambda on the last two)
               and their gradients w.r.t. the composed points, normals, displacements, residuals
               and weights
  compose_bwd, decoder_bwd, lbs_bwd, sample_bwd, unet_bwd   the backward pass, module by module
  adam         latent L2 gradient on z_fine, Adam step (network lr, code lr), zero_grad

Phase boundaries detach tensors so that each backward can be timed alone; the headline step_ms is
the same step without boundaries (one loss.backward()). Output: a JSON file (--out) and a table.

Run it with the venv of bench/torch_venv.sh:
  bench/torch_venv.sh /path/venv && /path/venv/bin/python bench/torch_train_step.py --out paper.json
"""
import argparse
import json
import math
import os
import platform
import resource
import statistics
import sys
import time

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

PHASES = ["load", "unet_fwd", "sample_fwd", "lbs_fwd", "decoder_fwd", "compose_fwd", "knn", "losses",
          "compose_bwd", "decoder_bwd", "lbs_bwd", "sample_bwd", "unet_bwd", "adam"]

# lib/model/config.hpp defaults (LossConfig, ModelConfig): the paper's weights, the step taken late
# enough in training that every term is on (epoch >= normal_start_epoch 100, > adaptive_start 10).
LOSS = dict(s2m=1e4, m2s=1e4, normal=1.0, rgl=2e3, lbs=50.0, reproj=500.0, latent=1.0)
TRANSF_SCALING = 0.02
LR_NETWORK, LR_CODES = 3e-4, 5e-4
SOFTPLUS_BETA, SOFTPLUS_THRESHOLD = 100.0, 20.0


# ---- networks ------------------------------------------------------------------------------------

class UNet(nn.Module):
    """UnetNoCond7DS (lib/nn/unet.cpp): 7 down convs 4x4 s2 p1 (no bias), LeakyReLU(0.2) before all
    but the first (in place in the reference, so the skips are the activated maps), BN2d(affine=False)
    on conv2-6; up blocks 1-4 ReLU -> ConvTranspose 4x4 s2 p1 (no bias), 5-7 ReLU -> bilinear x2
    (align_corners=False) -> Conv3x3 p1 (bias); BN(affine=False) on up blocks 1-6; concat skips."""

    def __init__(self, nf, out_ch, in_ch=3):
        super().__init__()
        ch = [nf, 2 * nf, 4 * nf, 8 * nf, 8 * nf, 8 * nf, 8 * nf]
        up = [8 * nf, 8 * nf, 8 * nf, 4 * nf, 2 * nf, nf, out_ch]
        self.down = nn.ModuleList(nn.Conv2d(in_ch if i == 0 else ch[i - 1], ch[i], 4, 2, 1, bias=False)
                                  for i in range(7))
        self.down_bn = nn.ModuleList(nn.BatchNorm2d(ch[i], affine=False) for i in range(1, 6))
        self.up = nn.ModuleList()
        for j in range(7):
            cin = ch[6] if j == 0 else up[j - 1] + ch[6 - j]
            self.up.append(nn.ConvTranspose2d(cin, up[j], 4, 2, 1, bias=False) if j < 4
                           else nn.Conv2d(cin, up[j], 3, 1, 1, bias=True))
        self.up_bn = nn.ModuleList(nn.BatchNorm2d(up[j], affine=False) for j in range(6))

    def forward(self, x):
        h = F.leaky_relu(self.down[0](x), 0.2)
        skips = [h]
        for i in range(1, 6):
            h = F.leaky_relu(self.down_bn[i - 1](self.down[i](h)), 0.2)
            skips.append(h)
        d7 = self.down[6](h)
        cat = torch.cat([self.up_bn[0](self.up[0](F.relu(d7))), skips[5]], 1)
        for j in range(1, 7):
            h = F.relu(cat)
            if j >= 4:
                h = F.interpolate(h, scale_factor=2, mode="bilinear", align_corners=False)
            h = self.up[j](h)
            if j < 6:
                cat = torch.cat([self.up_bn[j](h), skips[5 - j]], 1)
        return h


def pointwise(cin, cout, layout):
    """A 1x1 layer over points: Linear on [N, C] or Conv1d(k=1) on [B, C, Q] (same math)."""
    return nn.Linear(cin, cout) if layout == "linear" else nn.Conv1d(cin, cout, 1)


def cat_ch(xs, layout):
    return torch.cat(xs, 1)  # channels are dim 1 in both layouts ([N, C] and [B, C, Q])


class Hidden(nn.Module):
    """Decoder hidden layer: 1x1 layer -> BatchNorm1d (training: stats over B x Q) -> Softplus."""

    def __init__(self, cin, cout, layout):
        super().__init__()
        self.lin = pointwise(cin, cout, layout)
        self.bn = nn.BatchNorm1d(cout)

    def forward(self, x):
        return F.softplus(self.bn(self.lin(x)), beta=SOFTPLUS_BETA, threshold=SOFTPLUS_THRESHOLD)


class ShapeDecoder(nn.Module):
    """ShapeDecoderDeep (lib/nn/shape_decoder.cpp): layers 1-5 shared (5 reads cat(input, h4)),
    coordinate head 6, 7, 8 -> 3 and normal head 6N, 7N, 8N -> 3 from h5; PyTorch default init."""

    def __init__(self, cin, width, layout):
        super().__init__()
        w = width
        self.l1, self.l2, self.l3, self.l4 = (Hidden(cin, w, layout), Hidden(w, w, layout),
                                              Hidden(w, w, layout), Hidden(w, w, layout))
        self.l5 = Hidden(cin + w, w, layout)
        self.l6, self.l7, self.l8 = Hidden(w, w, layout), Hidden(w, w, layout), pointwise(w, 3, layout)
        self.l6n, self.l7n, self.l8n = Hidden(w, w, layout), Hidden(w, w, layout), pointwise(w, 3, layout)
        self.layout = layout

    def forward(self, x):
        h4 = self.l4(self.l3(self.l2(self.l1(x))))
        h5 = self.l5(cat_ch([x, h4], self.layout))
        return self.l8(self.l7(self.l6(h5))), self.l8n(self.l7n(self.l6n(h5)))


def nerf_pe(uv, freqs, dim):
    """NeRF positional encoding, include-input, sin/cos(2^k u) for k < freqs, no pi (lbs_net.hpp)."""
    out = [uv]
    for k in range(freqs):
        out += [torch.sin(uv * float(2 ** k)), torch.cos(uv * float(2 ** k))]
    return torch.cat(out, dim)


class LbsNet(nn.Module):
    """LBS_Net_Scanimate (lib/nn/lbs_net.cpp): PE(uv) | z_fine sample -> W -> W -> cat(h2, input) -> W
    -> J, LeakyReLU(0.01), softmax over joints; init N(0, 0.02), zero bias."""

    def __init__(self, cin, width, joints, layout):
        super().__init__()
        self.fc0, self.fc1 = pointwise(cin, width, layout), pointwise(width, width, layout)
        self.fc2, self.fc3 = pointwise(width + cin, width, layout), pointwise(width, joints, layout)
        for m in (self.fc0, self.fc1, self.fc2, self.fc3):
            nn.init.normal_(m.weight, 0.0, 0.02)
            nn.init.zeros_(m.bias)
        self.layout = layout

    def forward(self, x):
        h = F.leaky_relu(self.fc1(F.leaky_relu(self.fc0(x), 0.01)), 0.01)
        h = F.leaky_relu(self.fc2(cat_ch([h, x], self.layout)), 0.01)
        return torch.softmax(self.fc3(h), 1)


# ---- the step ------------------------------------------------------------------------------------

class Step:
    def __init__(self, a):
        self.a = a
        B, Q, S, J = a.batch, a.queries, a.scan_points, a.joints
        R, G, pf, gf = a.posmap_res, a.geom_map_res, a.pose_feat, a.geom_feat
        self.layout = a.mlp
        g = torch.Generator().manual_seed(a.seed)
        rnd = lambda *s: torch.randn(*s, generator=g)
        uni = lambda *s: torch.rand(*s, generator=g)

        # Networks and codes (FineNet: UNet, decoder, LBS net, z_fine ~ N(0, 0.01)).
        self.unet = UNet(a.unet_nf, pf)
        self.dec = ShapeDecoder(pf + gf + 2 + 3, a.width, self.layout)
        self.pe_rows = 2 * (1 + 2 * a.lbs_pe_freqs)
        self.lbs = LbsNet(self.pe_rows + gf, a.lbs_width, J, self.layout)
        self.z = nn.Parameter(rnd(1, gf, G, G) * 0.01)
        for m in (self.unet, self.dec, self.lbs):
            m.train()
        net_params = [p for m in (self.unet, self.dec, self.lbs) for p in m.parameters()]
        adam_kw = {"fused": True} if a.adam == "fused" else {"foreach": a.adam == "foreach"}
        self.opt = torch.optim.Adam([{"params": net_params, "lr": LR_NETWORK},
                                     {"params": [self.z], "lr": LR_CODES}], **adam_kw)
        self.n_params = sum(p.numel() for p in net_params) + self.z.numel()

        # Per-query constants (bound once, as FineNet::bind): UVs in [-1, 1], template normals,
        # base points xhat (the coarse points), canonical body bhat, L_LBS target weights.
        self.uv = uni(Q, 2) * 2 - 1
        tn = F.normalize(rnd(Q, 3), dim=1)
        self.xhat = rnd(Q, 3) * 0.3
        self.bhat = self.xhat + rnd(Q, 3) * 0.01
        self.w_target = torch.softmax(rnd(Q, J) * 3, 1)  # [Q, J], shared by the frames
        # grid_sample grids: pose maps per frame at the Q UVs; z_fine (one map) at all B*Q points,
        # as skirt's GridSampler with a shared frame map (the same UVs sampled once per frame).
        self.grid_pose = self.uv.view(1, 1, Q, 2).expand(B, 1, Q, 2).contiguous()
        self.grid_geom = self.uv.repeat(B, 1).view(1, 1, B * Q, 2).contiguous()
        if self.layout == "linear":  # [N, C], point j = f*Q + i
            self.dec_const = torch.cat([self.uv, tn], 1).repeat(B, 1)
            self.uv_pts = self.uv.repeat(B, 1)
        else:  # [B, C, Q]
            self.dec_const = torch.cat([self.uv, tn], 1).t().unsqueeze(0).expand(B, 5, Q).contiguous()
            self.uv_pts = self.uv.t().unsqueeze(0).expand(B, 2, Q).contiguous()

        # A frame store to load batches from (frames = 2B): posmaps, joint transforms (random
        # rigid-ish 3x4), posed body b at the queries, scans and unit scan normals.
        nF = 2 * B
        self.store = dict(
            posmap=rnd(nF, 3, R, R) * 0.5,
            A=self.random_transforms(nF, J, g),
            b=rnd(nF, Q, 3) * 0.3,
            scan=rnd(nF, S, 3) * 0.3,
            scan_n=F.normalize(rnd(nF, S, 3), dim=2),
        )
        self.batch = {k: torch.empty((B,) + v.shape[1:]) for k, v in self.store.items()}
        self.order = torch.randperm(nF * 1000, generator=g) % nF
        self.step_no = 0

    @staticmethod
    def random_transforms(nF, J, g):
        q = F.normalize(torch.randn(nF, J, 4, generator=g) * torch.tensor([4.0, 1, 1, 1]), dim=2)
        w, x, y, z = q.unbind(2)
        Rm = torch.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
                          2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
                          2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], 2)
        Rm = Rm.view(nF, J, 3, 3)
        t = torch.randn(nF, J, 3, 1, generator=g) * 0.1
        return torch.cat([Rm, t], 3).reshape(nF, J, 12)

    # -- pieces shared by the phased and the whole step --

    def load(self):
        B = self.a.batch
        idx = self.order[(self.step_no * B) % len(self.order):][:B]
        if len(idx) < B:
            idx = self.order[:B]
        self.step_no += 1
        for k, v in self.store.items():
            torch.index_select(v, 0, idx, out=self.batch[k])

    def sample(self, unet_out):
        a, B, Q = self.a, self.a.batch, self.a.queries
        pose = F.grid_sample(unet_out, self.grid_pose, mode="bilinear", padding_mode="zeros",
                             align_corners=True)  # [B, P, 1, Q]
        geom = F.grid_sample(self.z, self.grid_geom, mode="bilinear", padding_mode="zeros",
                             align_corners=True)  # [1, G_f, 1, B*Q]
        if self.layout == "linear":
            pose = pose.view(B, a.pose_feat, Q).permute(0, 2, 1).reshape(B * Q, a.pose_feat)
            geom = geom.view(a.geom_feat, B * Q).t()
        else:
            pose = pose.view(B, a.pose_feat, Q)
            geom = geom.view(a.geom_feat, B, Q).permute(1, 0, 2)
        dec_in = torch.cat([pose, geom, self.dec_const], 1)
        return dec_in, geom

    def lbs_forward(self, code):
        pe = nerf_pe(self.uv_pts, self.a.lbs_pe_freqs, 1)
        return self.lbs(torch.cat([pe, code], 1))

    def to_points(self, t):
        """[N, C] or [B, C, Q] -> [B, Q, C]."""
        B, Q = self.a.batch, self.a.queries
        return t.view(B, Q, -1) if self.layout == "linear" else t.transpose(1, 2)

    def compose(self, r, nh, w):
        """kernels/model_compose.cl: r, nh, w in network layout -> x, n, disp, e as [B, Q, 3]."""
        r, nh, w = self.to_points(r), self.to_points(nh), self.to_points(w)
        A, b = self.batch["A"], self.batch["b"]
        T = torch.bmm(w, A).view(w.shape[0], w.shape[1], 3, 4)  # blended 3x4 transforms
        Rb, t = T[..., :3], T[..., 3]
        disp = TRANSF_SCALING * torch.einsum("bqac,bqc->bqa", Rb, r)
        x = torch.einsum("bqac,qc->bqa", Rb, self.xhat) + t + disp
        u = torch.einsum("bqac,bqc->bqa", Rb, nh)
        n = u * torch.rsqrt(torch.clamp((u * u).sum(2, keepdim=True), min=1e-20))
        e = torch.einsum("bqac,qc->bqa", Rb, self.bhat) + t - b
        return x, n, disp, e, w

    @staticmethod
    def adaptive_weights(radius):
        """Binary point-adaptive weights: radius < mean + std (unbiased) over the whole batch."""
        return (radius < radius.mean() + radius.std()).float()

    def losses(self, x, n, disp, e, w, nnr):
        """Stage::losses_and_backward's terms (all means over the whole batch), weighted total.
        nnr = (idx_s2p, idx_p2s, lam); lam multiplies L_LBS and L_reproj (not L_rgl)."""
        idx_s2p, idx_p2s, lam = nnr
        scan, scan_n = self.batch["scan"], self.batch["scan_n"]
        p_nn = torch.gather(x, 1, idx_s2p.unsqueeze(2).expand(-1, -1, 3))
        s2m = ((scan - p_nn) ** 2).sum(2).mean()
        i3 = idx_p2s.unsqueeze(2).expand(-1, -1, 3)
        q, nq = torch.gather(scan, 1, i3), torch.gather(scan_n, 1, i3)
        m2s = (((q - x) * nq).sum(2) ** 2).mean()
        normal = (n - nq).abs().mean()
        rgl = (disp ** 2).mean()
        lbs = (lam.unsqueeze(2) * (w - self.w_target).abs()).mean()
        reproj = (lam * (e ** 2).sum(2)).mean()
        terms = dict(s2m=s2m, m2s=m2s, normal=normal, rgl=rgl, lbs=lbs, reproj=reproj)
        total = sum(LOSS[k] * v for k, v in terms.items())
        return total, terms

    def adam(self):
        # latent_l2_grad: d/dz of latent * mean(z^2).
        self.z.grad.add_(self.z.detach(), alpha=2.0 * LOSS["latent"] / self.z.numel())
        self.opt.step()
        self.opt.zero_grad(set_to_none=True)

    # -- nearest neighbours --

    def knn(self, x, method):
        """idx_s2p [B,S], idx_p2s [B,Q] (int64) and K=5 radii [B,Q] of the predictions x [B,Q,3]."""
        scan = self.batch["scan"]
        if method == "kdtree":
            from scipy.spatial import cKDTree
            xs, ss = x.numpy(), scan.numpy()
            out = [[], [], []]
            for f in range(x.shape[0]):
                tp = cKDTree(xs[f], balanced_tree=False, compact_nodes=False)
                ts = cKDTree(ss[f], balanced_tree=False, compact_nodes=False)
                out[0].append(tp.query(ss[f], k=1, workers=self.a.threads)[1])
                out[1].append(ts.query(xs[f], k=1, workers=self.a.threads)[1])
                d5 = tp.query(xs[f], k=5, workers=self.a.threads)[0]
                out[2].append(d5[:, 1:].mean(1))
            return (torch.from_numpy(np.stack(out[0]).astype(np.int64)),
                    torch.from_numpy(np.stack(out[1]).astype(np.int64)),
                    torch.from_numpy(np.stack(out[2]).astype(np.float32)))
        # Chunked brute force with torch.cdist (matrix-multiply form) and min / topk.
        chunk = max(1, (64 << 20) // (4 * max(x.shape[1], scan.shape[1])))
        def nearest(qs, ref, k):
            d, i = [], []
            for c in range(0, qs.shape[0], chunk):
                dist = torch.cdist(qs[c:c + chunk], ref, compute_mode="use_mm_for_euclid_dist")
                if k == 1:
                    dd, ii = dist.min(1)
                else:
                    dd, ii = dist.topk(k, 1, largest=False)
                d.append(dd), i.append(ii)
            return torch.cat(d), torch.cat(i)
        i_s2p, i_p2s, rad = [], [], []
        for f in range(x.shape[0]):
            i_s2p.append(nearest(scan[f], x[f], 1)[1])
            i_p2s.append(nearest(x[f], scan[f], 1)[1])
            d5 = nearest(x[f], x[f], 5)[0]
            rad.append(d5[:, 1:].mean(1))  # sorted ascending; column 0 is the point itself
        return torch.stack(i_s2p), torch.stack(i_p2s), torch.stack(rad)

    # -- the two step variants --

    def step_phased(self, knn_method):
        t = {}
        clock = [time.perf_counter()]

        def mark(name):
            now = time.perf_counter()
            t[name] = (now - clock[0]) * 1e3
            clock[0] = now

        self.load(); mark("load")
        unet_out = self.unet(self.batch["posmap"])
        unet_out_d = unet_out.detach().requires_grad_(); mark("unet_fwd")
        dec_in, geom = self.sample(unet_out_d)
        dec_in_d, code_d = dec_in.detach().requires_grad_(), geom.detach().requires_grad_(); mark("sample_fwd")
        w = self.lbs_forward(code_d)
        w_d = w.detach().requires_grad_(); mark("lbs_fwd")
        r, nh = self.dec(dec_in_d)
        r_d, nh_d = r.detach().requires_grad_(), nh.detach().requires_grad_(); mark("decoder_fwd")
        x, n, disp, e, _ = self.compose(r_d, nh_d, w_d)
        geo = [v.detach().requires_grad_() for v in (x, n, disp, e)]
        w_l = self.to_points(w_d.detach()).requires_grad_(); mark("compose_fwd")
        nnr = self.knn(geo[0].detach(), knn_method)
        nnr = (nnr[0], nnr[1], self.adaptive_weights(nnr[2])); mark("knn")
        total, terms = self.losses(*geo, w_l, nnr)
        grads = torch.autograd.grad(total, geo + [w_l]); mark("losses")
        torch.autograd.backward([x, n, disp, e], list(grads[:4]))
        dw = w_d.grad + (grads[4].view_as(w_d) if self.layout == "linear" else grads[4].transpose(1, 2))
        mark("compose_bwd")
        torch.autograd.backward([r, nh], [r_d.grad, nh_d.grad]); mark("decoder_bwd")
        w.backward(dw); mark("lbs_bwd")
        torch.autograd.backward([dec_in, geom], [dec_in_d.grad, code_d.grad]); mark("sample_bwd")
        unet_out.backward(unet_out_d.grad); mark("unet_bwd")
        self.adam(); mark("adam")
        return t, {k: v.item() for k, v in terms.items()} | {"total": total.item()}

    def step_whole(self, knn_method):
        self.load()
        dec_in, geom = self.sample(self.unet(self.batch["posmap"]))
        w = self.lbs_forward(geom)
        r, nh = self.dec(dec_in)
        x, n, disp, e, wp = self.compose(r, nh, w)
        i_s2p, i_p2s, radius = self.knn(x.detach(), knn_method)
        total, _ = self.losses(x, n, disp, e, wp, (i_s2p, i_p2s, self.adaptive_weights(radius)))
        total.backward()
        self.adam()
        return total.item()


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--batch", type=int, default=4)
    p.add_argument("--queries", type=int, default=47911, help="queries per frame")
    p.add_argument("--scan-points", type=int, default=40000, help="scan points per frame")
    p.add_argument("--joints", type=int, default=22)
    p.add_argument("--posmap-res", type=int, default=128)
    p.add_argument("--unet-nf", type=int, default=32)
    p.add_argument("--pose-feat", type=int, default=64)
    p.add_argument("--geom-feat", type=int, default=64)
    p.add_argument("--geom-map-res", type=int, default=128)
    p.add_argument("--width", type=int, default=256, help="shape decoder width")
    p.add_argument("--lbs-width", type=int, default=256)
    p.add_argument("--lbs-pe-freqs", type=int, default=6)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--warmup", type=int, default=2)
    p.add_argument("--out", default=None, help="JSON output file")
    p.add_argument("--label", default="paper")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--knn", choices=["auto", "kdtree", "cdist"], default="auto",
                   help="auto: time both once on the first batch, use the faster")
    p.add_argument("--knn-compare-frames", type=int, default=1,
                   help="frames the brute-force cdist is timed on in --knn auto (scaled to the batch)")
    p.add_argument("--mlp", choices=["linear", "conv1d"], default="linear",
                   help="1x1 layers as Linear on [B*Q, C] or Conv1d on [B, C, Q]")
    p.add_argument("--adam", choices=["fused", "foreach", "for"], default="fused",
                   help="torch.optim.Adam implementation")
    return p.parse_args(argv)


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def main(argv=None):
    a = parse_args(argv)
    torch.set_num_threads(a.threads)
    torch.set_flush_denormal(True)
    torch.manual_seed(a.seed)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    st = Step(a)
    setup_s = time.perf_counter() - t0

    # Nearest-neighbour method: both once on the first batch's predictions (no grad), compared.
    # The brute-force cdist is timed on --knn-compare-frames frames and scaled to the batch (at the
    # paper size it takes minutes per frame on 2 cores); the answers must agree.
    knn_compare = {}
    knn_method = a.knn
    if a.knn == "auto":
        with torch.no_grad():
            st.load()
            dec_in, geom = st.sample(st.unet(st.batch["posmap"]))
            w = st.lbs_forward(geom)
            r, nh = st.dec(dec_in)
            x = st.compose(r, nh, w)[0].contiguous()
            nf = max(1, min(a.knn_compare_frames, a.batch))
            res, t_kd = {}, time.perf_counter()
            res["kdtree"] = st.knn(x, "kdtree")
            knn_compare["kdtree"] = (time.perf_counter() - t_kd) * 1e3
            t_bf = time.perf_counter()
            res["cdist"] = st.knn(x[:nf], "cdist")
            knn_compare["cdist"] = (time.perf_counter() - t_bf) * 1e3 * a.batch / nf
            knn_compare["cdist_frames_timed"] = nf
            scan = st.batch["scan"][:nf]
            for which in (0, 1):  # same answers up to ties: the matched distances agree
                q, ref = (scan, x[:nf]) if which == 0 else (x[:nf], scan)
                dd = [(q - torch.gather(ref, 1, res[m][which][:nf].unsqueeze(2).expand(-1, -1, 3))).norm(dim=2)
                      for m in res]
                assert torch.allclose(dd[0], dd[1], atol=1e-5), "kdtree and cdist disagree"
            assert torch.allclose(res["kdtree"][2][:nf], res["cdist"][2], atol=1e-4), "kNN radii disagree"
        knn_method = min(("kdtree", "cdist"), key=knn_compare.get)
        print(f"knn: kdtree {knn_compare['kdtree']:.0f} ms, cdist {knn_compare['cdist']:.0f} ms "
              f"(timed on {nf} of {a.batch} frames, scaled) -> {knn_method}", flush=True)

    phase_runs, sums, losses = [], [], None
    for i in range(a.warmup + a.repeats):
        t, losses = st.step_phased(knn_method)
        if i >= a.warmup:
            phase_runs.append(t)
            sums.append(sum(t.values()))
    step_all = []
    for i in range(a.warmup + a.repeats):
        t1 = time.perf_counter()
        st.step_whole(knn_method)
        if i >= a.warmup:
            step_all.append((time.perf_counter() - t1) * 1e3)
    load1 = os.getloadavg()

    phases = {p: median([r[p] for r in phase_runs]) for p in PHASES}
    sizes = {k: getattr(a, k) for k in ("batch", "queries", "scan_points", "joints", "posmap_res", "unet_nf",
                                         "pose_feat", "geom_feat", "geom_map_res", "width", "lbs_width",
                                         "lbs_pe_freqs")}
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")),
               platform.processor())
    out = {
        "label": a.label,
        "torch_version": torch.__version__,
        "threads": a.threads,
        "knn_method": knn_method,
        "knn_compare_ms": knn_compare,
        "mlp_layout": a.mlp,
        "adam_impl": a.adam,
        "sizes": sizes,
        "step_ms": median(step_all),
        "step_ms_all": step_all,
        "phase_sum_ms": median(sums),
        "phase_sum_ms_all": sums,
        "step_ms_min": min(step_all) if step_all else float("nan"),
        "phase_sum_ms_min": min(sums) if sums else float("nan"),
        "phases": phases,
        "phases_all": {p: [r[p] for r in phase_runs] for p in PHASES},
        "repeats": a.repeats,
        "warmup": a.warmup,
        "params": st.n_params,
        "losses_last": losses,
        "setup_s": setup_s,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "loadavg_start": load0,
        "loadavg_end": load1,
        "cpu": cpu,
        "python": sys.version.split()[0],
        "mkldnn": torch.backends.mkldnn.is_available(),
        "mkl": torch.backends.mkl.is_available(),
    }
    if a.out:
        with open(a.out, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")

    print(f"\n{a.label}: torch {torch.__version__}, {a.threads} threads, knn {knn_method}, mlp {a.mlp}, "
          f"adam {a.adam}; load avg {load0[0]:.2f} -> {load1[0]:.2f}")
    print("sizes: " + " ".join(f"{k}={v}" for k, v in sizes.items()))
    print(f"{'phase':<12} {'median ms':>10} {'%':>6}")
    ps = out["phase_sum_ms"]
    for p in PHASES:
        print(f"{p:<12} {phases[p]:>10.1f} {100 * phases[p] / ps:>6.1f}")
    print(f"{'phase_sum':<12} {ps:>10.1f}")
    print(f"{'step_ms':<12} {out['step_ms']:>10.1f}   (whole step, no phase boundaries; "
          f"sum/step = {ps / out['step_ms']:.3f})")
    print(f"min over repeats: step {out['step_ms_min']:.1f} ms, phase sum {out['phase_sum_ms_min']:.1f} ms; "
          f"peak RSS {out['peak_rss_mb']:.0f} MB")
    return out


if __name__ == "__main__":
    main()
