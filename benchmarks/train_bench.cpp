// Trainer figures (docs/benchmarks.md (section train)): tuples/s of the training loop on the CPU
// with the tiny backbone, the share of the loop's time spent waiting for data, and a
// learning check: Recall@1 of a held-out simulated session against the training session,
// before and after training.
//
//   /usr/bin/python3 scripts/export_dinov3.py --random-init --preset tiny --seed 3 -o /tmp/tiny.pt
//   build/benchmarks/train_bench /tmp/tiny.pt [epochs=5] [workers=2] [image noise=0.15] [lora
//   lr=1e-3] [head lr=1e-2]
//
// The "simulated sessions" are the synthetic blob world of tests/train/synthetic.h: a
// top-down image of Gaussian blobs fixed in the world around each pose; the held-out
// session drives the same loop with other pose noise, other image noise and random yaw.

#include <fmt/format.h>
#include <torch/torch.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "model/place_model.h"
#include "support/test_support.h"
#include "train/batch_loader.h"
#include "train/checkpoint_store.h"
#include "train/synthetic.h"
#include "train/trainer.h"
#include "train/validation.h"

namespace {

using namespace lidarpr;
using namespace lidarpr::train;

constexpr ImageShape kShape{3, 32, 64};

/// The frames of a source rendered once into memory; read() copies (and for a yaw rolls
/// the columns), which costs what a read from the memory-mapped cache costs (a copy of
/// [C, H, W] values), unlike the blob renderer.
class PrerenderedSource : public FrameSource {
 public:
  explicit PrerenderedSource(const FrameSource& source)
      : shape_(source.shape()), pixels_(source.size() * shape_.elements()) {
    for (std::size_t i = 0; i < source.size(); ++i)
      source.read(i, 0.0, pixels_.data() + i * shape_.elements());
  }
  std::size_t size() const override { return pixels_.size() / shape_.elements(); }
  ImageShape shape() const override { return shape_; }
  void read(std::size_t index, double yaw_rad, float* out) const override {
    const float* in = pixels_.data() + index * shape_.elements();
    const int w = shape_.width;
    const int shift = ((static_cast<int>(std::lround(yaw_rad * w / (2 * M_PI))) % w) + w) % w;
    for (int row = 0; row < shape_.channels * shape_.height; ++row) {
      const float* src = in + static_cast<std::size_t>(row) * w;
      float* dst = out + static_cast<std::size_t>(row) * w;
      std::copy(src, src + (w - shift), dst + shift);
      std::copy(src + (w - shift), src + w, dst);
    }
  }

 private:
  ImageShape shape_;
  std::vector<float> pixels_;
};

std::vector<float> describe(model::PlaceModel& model, const FrameSource& source,
                            const std::vector<double>& yaw) {
  std::vector<float> out;
  std::vector<float> pixels(kShape.elements() * 16);
  for (std::size_t begin = 0; begin < source.size(); begin += 16) {
    const std::size_t n = std::min<std::size_t>(16, source.size() - begin);
    for (std::size_t i = 0; i < n; ++i)
      source.read(begin + i, yaw[begin + i], pixels.data() + i * kShape.elements());
    auto images = torch::from_blob(
        pixels.data(), {static_cast<long>(n), kShape.channels, kShape.height, kShape.width},
        torch::kFloat32);
    auto d = torch::nn::functional::normalize(model.describe(images),
                                              torch::nn::functional::NormalizeFuncOptions().dim(1))
                 .contiguous();
    out.insert(out.end(), d.data_ptr<float>(), d.data_ptr<float>() + d.numel());
  }
  return out;
}

double session_recall(model::PlaceModel& model, const FrameSource& database,
                      const data::FrameSet& db_frames, const FrameSource& queries,
                      const data::FrameSet& q_frames, const std::vector<double>& q_yaw) {
  const auto db = describe(model, database, std::vector<double>(database.size(), 0.0));
  const auto q = describe(model, queries, q_yaw);
  const std::size_t dim = db.size() / database.size();
  const auto targets = validation_targets(q_frames, db_frames, 5.0, false, -1);
  return recall_at_1({q.data(), queries.size(), dim}, {db.data(), database.size(), dim}, targets);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: train_bench <tiny backbone .pt> [epochs=5] [workers=2]\n");
    return 2;
  }
  try {
    const int epochs = argc > 2 ? std::atoi(argv[2]) : 5;
    const int workers = argc > 3 ? std::atoi(argv[3]) : 2;
    const double noise = argc > 4 ? std::atof(argv[4]) : 0.15;
    train::TrainerSettings config;
    config.seed = 1024;
    config.output.progress = ProgressMode::kOff;
    config.model.backbone = argv[1];
    config.model.device = "cpu";
    config.model.head.netvlad.clusters = 8;
    config.model.head.netvlad.kmeans_samples_per_image = 8;
    config.model.lora.rank = 4;
    config.model.lora.alpha = 8.0;
    auto& t = config.train;
    t.epochs = epochs;
    t.tuples.negatives = 5;
    t.tuples.exclude_frames = 5;
    t.validation.fraction = 0.2;
    t.validation.exclude_frames = 5;
    t.head_init_frames = 64;
    t.optimizer.lora.lr = argc > 5 ? std::atof(argv[5]) : 1e-3;
    t.optimizer.head.lr = argc > 6 ? std::atof(argv[6]) : 1e-2;
    t.data.workers = workers;

    const auto train_frames = train::testing::loop_frames(3, 48, 30.0, 7);
    const PrerenderedSource train_source(
        train::testing::BlobSource(train_frames, kShape, 5, noise));
    // The held-out session: the same world (blob seed 5), other pose noise, other image
    // noise, and a random yaw per query.
    const auto held_frames = train::testing::loop_frames(1, 48, 30.0, 99);
    const PrerenderedSource held_same_world(
        train::testing::BlobSource(held_frames, kShape, 5, noise, 16.0, 777));
    Rng yaw_rng(4242);
    std::vector<double> held_yaw;
    for (std::size_t i = 0; i < held_frames.size(); ++i)
      held_yaw.push_back(yaw_rng.uniform(0.0, 2 * M_PI));

    lidarpr::testing::TempDir run;
    double before = 0.0, before_upright = 0.0;
    const std::vector<double> upright(held_frames.size(), 0.0);
    Trainer trainer(config, "bench", run.path() / "run", train_frames, train_source);
    std::atomic<bool> never{false};
    {
      // Before: the model as the trainer starts it (NetVLAD k-means over patch features of
      // the training pool, same frames and generator as Trainer).
      model::PlaceModel initial(config.model, config.seed);
      std::vector<std::size_t> chosen;
      const std::size_t pool =
          train_frames.size() - static_cast<std::size_t>(std::llround(0.2 * train_frames.size()));
      for (std::size_t i = 0; i < 64; ++i) chosen.push_back(i * pool / 64);
      std::vector<float> pixels(kShape.elements() * chosen.size());
      for (std::size_t i = 0; i < chosen.size(); ++i)
        train_source.read(chosen[i], 0.0, pixels.data() + i * kShape.elements());
      auto images = torch::from_blob(pixels.data(), {static_cast<long>(chosen.size()), 3, 32, 64},
                                     torch::kFloat32);
      Rng rng = Rng(config.seed).derive("train.head_init");
      initial.initialize_head(initial.sample_patch_features(images, rng));
      before = session_recall(initial, train_source, train_frames, held_same_world, held_frames,
                              held_yaw);
      before_upright = session_recall(initial, train_source, train_frames, held_same_world,
                                      held_frames, upright);
    }
    const auto start = std::chrono::steady_clock::now();
    const auto summary = trainer.run(false, never);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    model::PlaceModel trained(config.model, config.seed);
    trained.load_checkpoint(summary.best_checkpoint / "model.pt");
    const double after =
        session_recall(trained, train_source, train_frames, held_same_world, held_frames, held_yaw);
    const double after_upright =
        session_recall(trained, train_source, train_frames, held_same_world, held_frames, upright);
    model::PlaceModel last(config.model, config.seed);
    last.load_checkpoint(summary.last_checkpoint / "model.pt");
    const double last_yaw =
        session_recall(last, train_source, train_frames, held_same_world, held_frames, held_yaw);
    const double last_upright =
        session_recall(last, train_source, train_frames, held_same_world, held_frames, upright);

    std::printf(
        "| epoch | loss | violating | mined violating | val R@1 | tuples/s | data wait "
        "|\n|---|---|---|---|---|---|---|\n");
    for (const auto& e : summary.epochs) {
      std::printf("| %d | %.4f | %.1f%% | %s | %.3f | %.1f | %.1f%% |\n", e.epoch + 1, e.loss,
                  100 * e.violating_share,
                  e.mined_violating_share >= 0
                      ? fmt::format("{:.1f}%", 100 * e.mined_violating_share).c_str()
                      : "-",
                  e.recall_at_1, e.tuples_per_second, 100 * e.data_wait_share);
    }
    std::printf(
        "\nheld-out session Recall@1 (48 queries vs %zu training frames)\n\n"
        "| queries | before | after (best, epoch %d) | after (last) |\n|---|---|---|---|\n"
        "| upright | %.3f | %.3f | %.3f |\n| random yaw | %.3f | %.3f | %.3f |\n\n"
        "training loop %.1f s, %lld steps\n",
        train_frames.size(), summary.best_epoch + 1, before_upright, after_upright, last_upright,
        before, after, last_yaw, seconds, static_cast<long long>(summary.global_step));
  } catch (const std::exception& error) {
    std::fprintf(stderr, "error: %s\n", error.what());
    return 1;
  }
  return 0;
}
