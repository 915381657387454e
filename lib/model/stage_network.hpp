// stage_network.hpp: StageNetwork, the interface through which a Stage drives its network (forward,
// backward, outputs, the optional predicted weights and posmap input), and its implementations over
// the coarse and fine networks.
#pragma once

#include <cstddef>

#include "base/error.hpp"
#include "model/networks.hpp"
#include "nn/tensor.hpp"

namespace skirt::model {

// The network a Stage drives, over the query set it is bound to: outputs in network layout [C][ld]
// (column j = frame * Q + query) and its backward pass. Optional parts default to absent.
class StageNetwork {
 public:
  virtual ~StageNetwork() = default;
  virtual void forward(bool training) = 0;
  // dw is null unless the network predicts weights.
  virtual void backward(const nn::PointView& dr, const nn::PointView& dn, const nn::PointView* dw) = 0;
  virtual nn::PointView coord() const = 0;   // residual r [3][ld]
  virtual nn::PointView normal() const = 0;  // normal n-hat [3][ld]
  virtual bool predicts_weights() const { return false; }
  // Predicted weights [J][ld]; only where predicts_weights().
  virtual nn::PointView weights() const { fail(ErrorCode::kInternal, "StageNetwork: no predicted weights"); }
  virtual bool has_unet_input() const { return false; }
  // The posmap input; only where has_unet_input().
  virtual nn::MapView unet_input() const { fail(ErrorCode::kInternal, "StageNetwork: no posmap input"); }
};

// The coarse network (no weights, no posmap input).
class CoarseStageNetwork : public StageNetwork {
 public:
  CoarseStageNetwork(Runtime& rt, CoarseNet& net) : rt_(rt), net_(net) {}
  void forward(bool training) override { net_.forward(rt_, training); }
  void backward(const nn::PointView& dr, const nn::PointView& dn, const nn::PointView*) override {
    net_.backward(rt_, dr, dn);
  }
  nn::PointView coord() const override { return net_.coord(); }
  nn::PointView normal() const override { return net_.normal(); }

 private:
  Runtime& rt_;
  CoarseNet& net_;
};

// The fine network: posmap input, and weights when it has an LBS network.
class FineStageNetwork : public StageNetwork {
 public:
  FineStageNetwork(Runtime& rt, FineNet& net) : rt_(rt), net_(net) {}
  void forward(bool training) override { net_.forward(rt_, training); }
  void backward(const nn::PointView& dr, const nn::PointView& dn, const nn::PointView* dw) override {
    net_.backward(rt_, dr, dn, dw);
  }
  nn::PointView coord() const override { return net_.coord(); }
  nn::PointView normal() const override { return net_.normal(); }
  bool predicts_weights() const override { return net_.has_lbs(); }
  nn::PointView weights() const override { return net_.weights(); }
  bool has_unet_input() const override { return true; }
  nn::MapView unet_input() const override { return net_.unet_input(); }

 protected:
  Runtime& rt_;
  FineNet& net_;
};

}  // namespace skirt::model
