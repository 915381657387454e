// train_cost.cpp: prior costs of the training phases (train_cost.hpp), in seconds-like units.
#include "model/train_cost.hpp"

namespace skirt::model {

namespace {
// Multiply-adds per point of the eight-layer shape decoder of width w over `in` input channels.
double decoder_flops(double in, double w) { return 2 * (in * w + 4 * w * w + (in + w) * w + 4 * w * w + 2 * w * 3); }
// Coefficients fitted to a quick-preset run on PoCL's CPU device (README, "Training progress"): per
// MLP FLOP (forward + backward), per query and scan point (nearest neighbours, losses), per step
// (launches), per field cell (the diffusion solve), per warm-up step. The UNet per posmap pixel: per
// unit of nf and per output channel, fitted to the UNet's share of bench_train_step's step (its phases
// times the step's CPU time) at nf 4/8/16/32 and 16/32/64 output channels (within ~15 %).
constexpr double kMlp = 1e-10, kPoint = 1e-6, kStep = 2e-2, kField = 1.3e-4, kWarmupStep = 5e-3;
constexpr double kUnetNf = 2.0e-7, kUnetOut = 3.4e-8;
}  // namespace

std::vector<JobEstimate::Phase> training_phases(const ModelConfig& cfg, int frames, int Qc, int Qf, int J) {
  const double B = cfg.batch, nb = (frames + cfg.batch - 1) / cfg.batch;
  const double S = cfg.scan_points;
  std::vector<JobEstimate::Phase> phases;
  if (cfg.needs_coarse()) {
    const double in = 3 * (2 * cfg.coarse.pe_freqs + 1) + 3 + cfg.coarse.code_dim;
    const double step = kStep + B * Qc * decoder_flops(in, cfg.coarse.width) * kMlp + B * (Qc + S) * kPoint;
    phases.push_back({"coarse", nb * cfg.coarse.epochs, step});
  }
  const bool need_field = cfg.needs_field();
  const double lbs_in = cfg.fine.lbs_input_dims() * (2 * cfg.fine.lbs_pe_freqs + 1) + cfg.fine.geom_feat;
  const double lbs_flops = cfg.predicts_weights()
                               ? 2 * (lbs_in * cfg.fine.lbs_width + 2.0 * cfg.fine.lbs_width * cfg.fine.lbs_width +
                                      double(cfg.fine.lbs_width) * J)
                               : 0;
  if (need_field) {
    const double cells = double(cfg.field.res_xy) * cfg.field.res_xy * cfg.field.res_z;
    // The warm-up fits the LBS network on one frame's queries per step (trainer.cpp).
    const double warmup =
        cfg.predicts_weights() ? cfg.fine.lbs_warmup_steps * (kWarmupStep + Qf * lbs_flops * kMlp) : 0;
    phases.push_back({"field", 1, cells * kField + warmup});
  }
  const double in = cfg.fine.pose_feat + cfg.fine.geom_feat + 2 + 3;
  const double unet = B * double(cfg.fine.posmap_res) * cfg.fine.posmap_res *
                      (kUnetNf * cfg.fine.unet_nf + kUnetOut * cfg.fine.pose_feat);
  const double step =
      kStep + B * Qf * (decoder_flops(in, cfg.fine.width) + lbs_flops) * kMlp + unet + B * (Qf + S) * kPoint;
  phases.push_back({"fine", nb * cfg.fine.epochs, step});
  return phases;
}

}  // namespace skirt::model
