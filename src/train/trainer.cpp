#include "train/trainer.h"

#include <ATen/core/Generator.h>
#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/atomic_file.h"
#include "core/checksum.h"
#include "core/error.h"
#include "core/float_buffer.h"
#include "core/progress.h"
#include "distributed/process_group.h"
#include "model/autocast_scope.h"
#include "model/lora.h"
#include "model/place_model.h"
#include "train/batch_loader.h"
#include "train/checkpoint_store.h"
#include "train/curves.h"
#include "train/epoch_plan.h"
#include "train/gradient_buckets.h"
#include "train/gradient_norm.h"
#include "train/mining.h"
#include "train/scalar_table.h"
#include "train/schedule.h"
#include "train/tensorboard.h"
#include "train/triplet_loss.h"
#include "train/tuples.h"
#include "train/validation.h"

namespace lidarpr::train {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

/// Scratch file of the pool's descriptor bank in the run folder, when it is too large for memory.
const char* const kBankScratch = "descriptor_bank.f32";

const std::vector<std::string> kStepColumns = {
    "step",      "epoch",   "step_in_epoch", "loss",         "tuples",
    "violating", "lr_lora", "lr_head",       "tuples_per_s", "seconds"};
const std::vector<std::string> kEpochColumns = {"epoch",
                                                "step",
                                                "loss",
                                                "violating_share",
                                                "mined_violating_share",
                                                "recall_at_1",
                                                "data_wait_share",
                                                "tuples_per_s",
                                                "seconds"};

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

data::FrameSet subset(const data::FrameSet& frames, std::size_t begin, std::size_t end) {
  data::FrameSet out;
  out.positions.assign(frames.positions.begin() + static_cast<std::ptrdiff_t>(begin),
                       frames.positions.begin() + static_cast<std::ptrdiff_t>(end));
  out.times.assign(frames.times.begin() + static_cast<std::ptrdiff_t>(begin),
                   frames.times.begin() + static_cast<std::ptrdiff_t>(end));
  out.frame_ids.assign(frames.frame_ids.begin() + static_cast<std::ptrdiff_t>(begin),
                       frames.frame_ids.begin() + static_cast<std::ptrdiff_t>(end));
  if (frames.headings.size() == frames.size()) {
    out.headings.assign(frames.headings.begin() + static_cast<std::ptrdiff_t>(begin),
                        frames.headings.begin() + static_cast<std::ptrdiff_t>(end));
  }
  return out;
}

void write_table(const fs::path& path, const ScalarTable& table) {
  atomic_write_file(path, table.to_csv());
}

ScalarTable read_table(const fs::path& path, const std::vector<std::string>& columns) {
  if (!fs::exists(path)) return ScalarTable(columns);
  return ScalarTable::from_csv(read_file(path), columns, path.string());
}

}  // namespace

std::string config_hash(const std::string& config_text) {
  return hex64(checksum64(config_text));
}

struct Trainer::Impl {
  Impl(const TrainerSettings& cfg, std::string text, fs::path dir, data::FrameSet all,
       const FrameSource& frame_source, std::size_t validation_session_frames,
       distributed::ProcessGroup* process_group);

  /// Rank 0 (or the only process) writes checkpoints, tables, TensorBoard and curves.
  bool writer() const { return group == nullptr || group->rank() == 0; }
  /// Copies rank 0's trainable parameters to every rank (no-op in one process).
  void synchronize_parameters();
  /// Sums the gradients of the trainable parameters over the ranks.
  /// The data-parallel gradient sums of the step's last backward (made at the first step,
  /// after a resume has loaded the parameters the hooks attach to).
  GradientBuckets& gradient_buckets();
  /// Ranks other than 0 drop out other units: their LoRA dropout stream is rank 0's
  /// derived by the rank (after a resume too, from rank 0's saved stream).
  void derive_rank_dropout_stream() {
    if (group == nullptr || group->rank() == 0 || !model.lora()) return;
    Rng stream(0);
    stream.set_state(model.lora()->dropout_rng_state());
    model.lora()->set_dropout_rng_state(
        stream.derive(static_cast<std::uint64_t>(group->rank())).state());
  }
  void scalar(const std::string& tag, std::int64_t step, double value) {
    if (events) events->add_scalar(tag, step, value);
  }

  void build_optimizer();
  std::vector<at::Tensor> trainable() const;
  void initialize_head();
  /// Descriptors [frames.size(), D] of `frames` (indices into the source), L2-normalised;
  /// in the run folder's scratch file `scratch_name` when larger than
  /// train.mining.bank_memory_mb.
  FloatBuffer describe(const std::vector<std::size_t>& frames, const std::string& label,
                       const std::string& scratch_name);
  /// Replaces `bank` by the pool's descriptors with the current weights (the old bank and
  /// its scratch file go first, so two never coexist); `step` is the bank_step to record.
  void describe_pool(const std::string& label, std::int64_t step);
  void mine(int epoch);
  double validate();
  /// One optimiser step on this rank's `batch`, part of a step of `step_tuples` tuples.
  StepRecord train_step(const ImageBatch& batch, int epoch, std::int64_t total_steps,
                        std::int64_t step_tuples);
  void save(bool is_best, TrainSummary& summary);
  void write_logs();
  void resume_from_checkpoint();
  /// model.head.whitening_dim > 0: fits PCA-whitening on the pool's descriptors with the
  /// weights of each of `best` and `last`, and stores it in their model.pt.
  void fit_whitening_into_checkpoints();

  TrainerSettings config;
  const TrainConfig& tc;
  std::string config_text;
  std::string hash;
  fs::path run_dir;
  data::FrameSet frames;
  const FrameSource& source;
  TrainSplit split;
  std::vector<std::size_t> pool_frames;
  std::vector<std::size_t> validation_frames;
  std::unique_ptr<TupleSampler> sampler;
  ValidationTargets targets;
  model::PlaceModel model;
  std::unique_ptr<torch::optim::AdamW> optimizer;
  bool has_lora_group = false;
  Rng order_rng;
  MiningState mining;
  TrainerState state;
  ScalarTable steps_table{kStepColumns};
  ScalarTable epochs_table{kEpochColumns};
  std::unique_ptr<EventWriter> events;
  std::unique_ptr<CheckpointStore> store;
  FloatBuffer bank;  ///< Pool descriptors at global step bank_step
  std::int64_t bank_step = -1;
  std::size_t descriptor_dim = 0;
  distributed::ProcessGroup* group = nullptr;
  std::unique_ptr<GradientBuckets> buckets;
  /// Time after backward waiting for the gradient and loss sums, this epoch: the
  /// communication that backward did not hide.
  double all_reduce_seconds = 0.0;
};

Trainer::Impl::Impl(const TrainerSettings& cfg, std::string text, fs::path dir, data::FrameSet all,
                    const FrameSource& frame_source, std::size_t validation_session_frames,
                    distributed::ProcessGroup* process_group)
    : config(cfg),
      tc(config.train),
      config_text(std::move(text)),
      hash(config_hash(config_text)),
      run_dir(std::move(dir)),
      frames(std::move(all)),
      source(frame_source),
      model(config.model, config.seed),
      order_rng(Rng(config.seed).derive("train.order")),
      group(process_group) {
  model.set_input(config.input);
  if (source.size() != frames.size()) {
    fail("the training image source has {} frames but {} poses were given", source.size(),
         frames.size());
  }
  const ImageShape shape = source.shape();
  if (shape.channels != config.model.input_channels) {
    fail("train.data.projection '{}' has {} channels but model.input_channels is {}",
         tc.data.projection, shape.channels, config.model.input_channels);
  }
  if (validation_session_frames > 0) {
    LIDARPR_CHECK(validation_session_frames < frames.size(),
                  "validation session of {} of {} frames", validation_session_frames,
                  frames.size());
    split = TrainSplit{frames.size() - validation_session_frames, frames.size()};
  } else {
    split = split_frames(frames.size(), tc.validation.fraction);
  }
  if (validation_session_frames == 0 && tc.validation.fraction > 0 && split.validation() == 0) {
    fail(
        "train.validation.fraction = {} holds out no frame of {}: raise it or set 0 to train "
        "without "
        "validation",
        tc.validation.fraction, frames.size());
  }
  pool_frames.resize(split.pool);
  std::iota(pool_frames.begin(), pool_frames.end(), std::size_t{0});
  for (std::size_t i = split.pool; i < split.total; ++i) validation_frames.push_back(i);
  const data::FrameSet pool = subset(frames, 0, split.pool);
  sampler = std::make_unique<TupleSampler>(pool, tc.tuples);
  if (split.validation() > 0) {
    targets = validation_targets(subset(frames, split.pool, split.total), pool,
                                 tc.tuples.positive_distance_m, tc.tuples.planar,
                                 tc.validation.exclude_frames);
    if (targets.with_positive() == 0 && validation_session_frames > 0) {
      fail(
          "train.validation.sequence '{}': none of its {} frames has a training frame within "
          "train.tuples.positive_distance_m = {} m, so Recall@1 is undefined: validate on a "
          "session of "
          "the same route (in the training sequences' world frame)",
          tc.validation.sequence, split.validation(), tc.tuples.positive_distance_m);
    }
    if (targets.with_positive() == 0) {
      fail(
          "train.validation: none of the {} held-out frames (the last {} of the training frames) "
          "has "
          "a frame of the training part within train.tuples.positive_distance_m = {} m (frame-id "
          "gap > "
          "train.validation.exclude_frames = {}), so Recall@1 is undefined: change "
          "train.validation.fraction, or set it to 0",
          split.validation(), tc.validation.fraction, tc.tuples.positive_distance_m,
          tc.validation.exclude_frames);
    }
    spdlog::info(
        "validation: {} {}, {} with a revisit in the {} training frames", split.validation(),
        validation_session_frames > 0 ? fmt::format("frames of session {}", tc.validation.sequence)
                                      : std::string("held-out frames"),
        targets.with_positive(), split.pool);
  } else {
    spdlog::info("validation off (train.validation.fraction = 0): `best` follows `last`");
  }
  descriptor_dim = static_cast<std::size_t>(model.descriptor_dim());
  derive_rank_dropout_stream();
  state.config_hash = hash;
  state.negatives = static_cast<std::size_t>(tc.tuples.negatives);
  build_optimizer();
}

void Trainer::Impl::build_optimizer() {
  const auto& o = tc.optimizer;
  const auto options = [&](double lr, double weight_decay) {
    auto opts = std::make_unique<torch::optim::AdamWOptions>(lr);
    opts->weight_decay(weight_decay).betas({o.beta1, o.beta2}).eps(o.eps);
    return opts;
  };
  std::vector<torch::optim::OptimizerParamGroup> groups;
  const auto lora = model.lora_parameters();
  has_lora_group = !lora.empty();
  // Group order is fixed (LoRA first when present): the learning rates are set by index.
  if (has_lora_group) groups.emplace_back(lora, options(o.lora.lr, o.lora.weight_decay));
  groups.emplace_back(model.head_parameters(), options(o.head.lr, o.head.weight_decay));
  optimizer = std::make_unique<torch::optim::AdamW>(std::move(groups),
                                                    torch::optim::AdamWOptions(o.head.lr));
}

std::vector<at::Tensor> Trainer::Impl::trainable() const {
  auto params = model.lora_parameters();
  for (const auto& p : model.head_parameters()) params.push_back(p);
  return params;
}

FloatBuffer Trainer::Impl::describe(const std::vector<std::size_t>& list, const std::string& label,
                                    const std::string& scratch_name) {
  const ImageShape shape = source.shape();
  const std::size_t batch_size = static_cast<std::size_t>(std::max(1, config.model.batch_size));
  // With several ranks, each describes a contiguous share; the shares are summed below.
  const std::size_t ranks = group != nullptr ? static_cast<std::size_t>(group->size()) : 1;
  const std::size_t rank = group != nullptr ? static_cast<std::size_t>(group->rank()) : 0;
  const std::size_t first = list.size() * rank / ranks, last = list.size() * (rank + 1) / ranks;
  const std::vector<std::size_t> share(list.begin() + static_cast<std::ptrdiff_t>(first),
                                       list.begin() + static_cast<std::ptrdiff_t>(last));
  BatchLoader loader(source, frame_batches(share, batch_size), 0, tc.data.workers,
                     tc.data.prefetch_batches);
  const std::string scratch =
      ranks > 1 ? fmt::format("{}.rank{}", scratch_name, rank) : scratch_name;
  FloatBuffer out(list.size() * descriptor_dim,
                  static_cast<std::size_t>(tc.mining.bank_memory_mb) << 20, run_dir / scratch);
  if (out.on_disk()) {
    spdlog::info(
        "{}: {:.1f} MiB of descriptors, above train.mining.bank_memory_mb = {}: kept in {}", label,
        static_cast<double>(out.size() * sizeof(float)) / (1 << 20), tc.mining.bank_memory_mb,
        out.file().string());
  }
  ProgressBar bar(label, share.size(), config.output.progress, config.output.progress_interval);
  std::size_t row = first;
  while (auto batch = loader.next()) {
    const auto images = torch::from_blob(
        batch->pixels.data(),
        {static_cast<std::int64_t>(batch->count), shape.channels, shape.height, shape.width},
        torch::kFloat32);
    auto descriptors = model.describe(images.to(model.device()));
    descriptors = torch::nn::functional::normalize(
                      descriptors, torch::nn::functional::NormalizeFuncOptions().dim(1).eps(1e-12))
                      .contiguous();
    LIDARPR_CHECK(static_cast<std::size_t>(descriptors.size(1)) == descriptor_dim,
                  "descriptor dim {} vs {}", descriptors.size(1), descriptor_dim);
    std::memcpy(out.data() + row * descriptor_dim, descriptors.data_ptr<float>(),
                batch->count * descriptor_dim * sizeof(float));
    row += batch->count;
    bar.advance(batch->count);
  }
  bar.finish();
  if (ranks > 1) {
    // Rows outside a rank's share are zero, so the sum over ranks is the whole bank.
    std::fill(out.data(), out.data() + first * descriptor_dim, 0.0f);
    std::fill(out.data() + last * descriptor_dim, out.data() + out.size(), 0.0f);
    std::vector<at::Tensor> whole = {
        torch::from_blob(out.data(), {static_cast<std::int64_t>(out.size())}, torch::kFloat32)};
    if (model.device().is_cuda()) whole[0] = whole[0].to(model.device());
    group->all_reduce_sum(whole, "gathering descriptors");
    if (model.device().is_cuda()) {
      std::memcpy(out.data(), whole[0].cpu().data_ptr<float>(), out.size() * sizeof(float));
    }
  }
  return out;
}

void Trainer::Impl::synchronize_parameters() {
  if (group == nullptr) return;
  torch::NoGradGuard no_grad;
  auto parameters = trainable();
  group->broadcast(parameters, 0, "broadcasting rank 0's parameters");
}

GradientBuckets& Trainer::Impl::gradient_buckets() {
  if (!buckets) {
    const auto bytes = static_cast<std::size_t>(tc.distributed.bucket_mb * 1024.0 * 1024.0);
    buckets =
        std::make_unique<GradientBuckets>(trainable(), std::max<std::size_t>(bytes, 1), *group);
    spdlog::info("gradient sums in {} bucket(s) of up to {} MiB, started during backward",
                 buckets->bucket_count(), tc.distributed.bucket_mb);
  }
  return *buckets;
}

void Trainer::Impl::initialize_head() {
  if (!model.head_needs_initialization()) return;
  const std::size_t count =
      std::min<std::size_t>(pool_frames.size(), static_cast<std::size_t>(tc.head_init_frames));
  std::vector<std::size_t> chosen;
  for (std::size_t i = 0; i < count; ++i) chosen.push_back(i * pool_frames.size() / count);
  spdlog::info("initialising the NetVLAD head: k-means on patch features of {} training frames",
               count);
  Rng rng = Rng(config.seed).derive("train.head_init");
  const ImageShape shape = source.shape();
  BatchLoader loader(
      source, frame_batches(chosen, static_cast<std::size_t>(std::max(1, config.model.batch_size))),
      0, tc.data.workers, tc.data.prefetch_batches);
  std::vector<at::Tensor> features;
  while (auto batch = loader.next()) {
    const auto images = torch::from_blob(
        batch->pixels.data(),
        {static_cast<std::int64_t>(batch->count), shape.channels, shape.height, shape.width},
        torch::kFloat32);
    features.push_back(model.sample_patch_features(images.to(model.device()), rng));
  }
  model.initialize_head(torch::cat(features, 0));
  build_optimizer();  // the head's parameters may have been replaced
}

void Trainer::Impl::describe_pool(const std::string& label, std::int64_t step) {
  bank = FloatBuffer();
  bank = describe(pool_frames, label, kBankScratch);
  bank_step = step;
}

void Trainer::Impl::mine(int epoch) {
  const auto start = Clock::now();
  if (bank_step != state.global_step) {
    describe_pool(fmt::format("mining bank (epoch {})", epoch + 1), state.global_step);
  }
  const DescriptorBankView view{bank.data(), pool_frames.size(), descriptor_dim};
  mining = mine_tuples(
      *sampler, view, tc.mining, tc.loss.margin, epoch,
      Rng(config.seed).derive("train.mining").derive(static_cast<std::uint64_t>(epoch)));
  state.mining_epoch = epoch;
  state.mining_violating = mining.violating;
  spdlog::info("epoch {}: mined {} tuples in {:.1f} s; {} ({:.1f}%) violate the margin {}",
               epoch + 1, mining.tuples.size(), seconds_since(start), mining.violating,
               100.0 * static_cast<double>(mining.violating) /
                   static_cast<double>(std::max<std::size_t>(1, mining.tuples.size())),
               tc.loss.margin);
}

double Trainer::Impl::validate() {
  if (validation_frames.empty()) return -1.0;
  if (bank_step != state.global_step) {
    describe_pool("validation database", state.global_step);
  }
  const auto queries = describe(validation_frames, "validation queries", "validation_queries.f32");
  return recall_at_1({queries.data(), validation_frames.size(), descriptor_dim},
                     {bank.data(), pool_frames.size(), descriptor_dim}, targets);
}

StepRecord Trainer::Impl::train_step(const ImageBatch& batch, int epoch, std::int64_t total_steps,
                                     std::int64_t step_tuples) {
  const auto start = Clock::now();
  const ImageShape shape = source.shape();
  const std::int64_t per_tuple = 2 + tc.tuples.negatives;
  // This rank's tuples; the loss is the mean over all `step_tuples` of the step.
  const std::int64_t tuples = static_cast<std::int64_t>(batch.count) / per_tuple;
  LIDARPR_CHECK(tuples * per_tuple == static_cast<std::int64_t>(batch.count), "batch of {} images",
                batch.count);
  const std::int64_t micro = std::max<std::int64_t>(
      1,
      tc.micro_batch_tuples > 0 ? std::min<std::int64_t>(tc.micro_batch_tuples, tuples) : tuples);
  const auto images = torch::from_blob(const_cast<float*>(batch.pixels.data()),
                                       {static_cast<std::int64_t>(batch.count), shape.channels,
                                        shape.height, shape.width},
                                       torch::kFloat32)
                          .to(model.device());
  const double factor = lr_factor(tc.schedule, state.global_step, total_steps, epoch);
  auto& groups = optimizer->param_groups();
  std::size_t g = 0;
  if (has_lora_group)
    static_cast<torch::optim::AdamWOptions&>(groups[g++].options())
        .lr(tc.optimizer.lora.lr * factor);
  static_cast<torch::optim::AdamWOptions&>(groups[g].options()).lr(tc.optimizer.head.lr * factor);

  model.train(true);
  optimizer->zero_grad();
  // The step's loss sum and violating count stay on the device until the step ends: one
  // host synchronisation a step instead of two per micro-batch.
  at::Tensor totals =
      torch::zeros({2}, torch::TensorOptions().dtype(torch::kFloat64).device(model.device()));
  const bool autocast = tc.autocast && model.device().is_cuda();
  if (group != nullptr && tuples == 0) gradient_buckets().arm();  // contributes zeros
  for (std::int64_t first = 0; first < tuples; first += micro) {
    const std::int64_t last = std::min(tuples, first + micro);
    // The last backward of the step starts the gradient sums as its gradients arrive.
    if (group != nullptr && last == tuples) gradient_buckets().arm();
    at::Tensor descriptors;
    {
      model::AutocastScope scope(autocast, model.config().autocast_dtype);
      descriptors = model.forward(images.slice(0, first * per_tuple, last * per_tuple));
    }
    const auto per =
        triplet_loss(descriptors.to(torch::kFloat32).view({last - first, per_tuple, -1}), tc.loss);
    // Gradient accumulation: each micro-batch contributes its share of the batch mean.
    (per.sum() / static_cast<double>(step_tuples)).backward();
    totals += torch::stack(
        {per.detach().sum().to(torch::kFloat64), (per.detach() > 0).sum().to(torch::kFloat64)});
  }
  if (group != nullptr) {
    const auto collective_start = Clock::now();
    gradient_buckets().finish();
    // After the buckets: every rank issues its collectives in one order.
    std::vector<at::Tensor> shared = {totals};
    group->all_reduce_sum(shared, "summing the step's loss");
    all_reduce_seconds += seconds_since(collective_start);
  }
  // The gradients' squared norm joins the totals: a non-finite loss or gradient is caught
  // before the optimiser writes it into the weights, in the step's one host copy.
  const at::Tensor host_totals =
      torch::cat({totals, squared_gradient_norm(trainable(), totals.options()).view({1})}).cpu();
  const double loss_sum = host_totals[0].item<double>();
  const auto violating = static_cast<std::int64_t>(std::llround(host_totals[1].item<double>()));
  const double gradient_norm2 = host_totals[2].item<double>();
  if (!std::isfinite(loss_sum) || !std::isfinite(gradient_norm2)) {
    fail(
        "training diverged at epoch {}, step {}: the {} is {}; the step was not applied and the "
        "last checkpoint is kept (lower train.optimizer lr or enable "
        "train.optimizer.grad_clip_norm)",
        epoch + 1, state.global_step + 1,
        std::isfinite(loss_sum) ? "gradient's squared norm" : "loss",
        std::isfinite(loss_sum) ? gradient_norm2 : loss_sum);
  }
  if (tc.optimizer.grad_clip_norm > 0)
    torch::nn::utils::clip_grad_norm_(trainable(), tc.optimizer.grad_clip_norm);
  optimizer->step();

  StepRecord record;
  record.epoch = epoch;
  record.loss = loss_sum / static_cast<double>(step_tuples);
  record.tuples = static_cast<std::size_t>(step_tuples);
  record.violating = static_cast<std::size_t>(violating);
  record.lr_factor = factor;
  record.seconds = seconds_since(start);
  return record;
}

void Trainer::Impl::write_logs() {
  if (!writer()) return;
  write_table(run_dir / "steps.csv", steps_table);
  write_table(run_dir / "epochs.csv", epochs_table);
  if (steps_table.empty()) return;
  const auto steps = steps_table.column("step");
  const auto losses = steps_table.column("loss");
  std::vector<double> epoch_x;
  for (double e : epochs_table.column("epoch")) epoch_x.push_back(e + 1);
  write_curves_png(
      run_dir / "curves.png",
      {{"loss per step",
        {{"loss", steps, losses}, {"moving average", steps, moving_average(losses, 20)}}},
       {"loss per epoch", {{"loss", epoch_x, epochs_table.column("loss")}}},
       {"validation and margin",
        {{"val Recall@1", epoch_x, epochs_table.column("recall_at_1")},
         {"violating share", epoch_x, epochs_table.column("violating_share")}}}});
}

void Trainer::Impl::save(bool is_best, TrainSummary& summary) {
  if (!writer()) return;
  if (model.lora()) state.lora_dropout_rng_state = model.lora()->dropout_rng_state();
  const auto folder = store->write(state, mining, is_best, [&](const fs::path& dir) {
    model.save_checkpoint(dir / "model.pt");
    torch::serialize::OutputArchive archive;
    optimizer->save(archive);
    auto generator = at::detail::getDefaultCPUGenerator();
    {
      std::lock_guard<std::mutex> lock(generator.mutex());
      archive.write("cpu_generator_state", generator.get_state());
    }
    std::ostringstream bytes;
    archive.save_to(bytes);
    atomic_write_file(dir / "optimizer.pt", bytes.str());
  });
  summary.last_checkpoint = folder;
  if (is_best) summary.best_checkpoint = folder;
  write_logs();
}

void Trainer::Impl::fit_whitening_into_checkpoints() {
  if (config.model.head.whitening_dim <= 0) return;
  // Every rank describes its share of the pool; rank 0 alone stores the result.
  std::vector<fs::path> folders;
  for (const char* link : {"last", "best"}) {
    const auto folder = store->link(link);
    if (folder && std::find(folders.begin(), folders.end(), *folder) == folders.end())
      folders.push_back(*folder);
  }
  // Whitening is fitted once, after training (as NetVLAD's PCA-whitening is): training
  // through a whitening that moves with the weights would change what the loss sees.
  for (const auto& folder : folders) {
    model.load_checkpoint(folder / "model.pt");  // without whitening: unwhitened descriptors
    if (model.whitening_fitted()) continue;      // a finished run resumed again
    // bank_step -1: the bank is not the live weights' any more.
    describe_pool(fmt::format("whitening descriptors ({})", folder.filename().string()), -1);
    const auto descriptors = torch::from_blob(
        bank.data(),
        {static_cast<std::int64_t>(pool_frames.size()), static_cast<std::int64_t>(descriptor_dim)},
        torch::kFloat32);
    model.fit_whitening(descriptors);
    if (!writer()) continue;
    model.save_checkpoint(folder / "model.pt");
    spdlog::info("{}: PCA-whitening {} -> {} fitted on the {} training frames and stored",
                 folder.string(), descriptor_dim, config.model.head.whitening_dim,
                 pool_frames.size());
  }
}

void Trainer::Impl::resume_from_checkpoint() {
  const auto last = store->link("last");
  if (!last) {
    fail("nothing to resume in {}: no checkpoint (expected the link {})", run_dir.string(),
         (store->folder() / "last").string());
  }
  state = CheckpointStore::read_state(*last, &mining);
  if (state.config_hash != hash) {
    fail(
        "checkpoint {} was written with config {} but {}/config.yaml now hashes to {}: the run's "
        "config was "
        "edited; resume needs the config it started with",
        last->string(), state.config_hash, run_dir.string(), hash);
  }
  if (!mining.empty() && mining.tuples.size() != sampler->anchors().size()) {
    fail(
        "checkpoint {} holds {} mined tuples but the training frames give {} anchors: the data "
        "changed",
        last->string(), mining.tuples.size(), sampler->anchors().size());
  }
  const std::size_t pool = sampler->pool_size();
  for (std::size_t t = 0; t < mining.tuples.size(); ++t) {
    const Tuple& tuple = mining.tuples[t];
    bool in_range = tuple.anchor < pool && tuple.positive < pool;
    for (const std::size_t negative : tuple.negatives) in_range = in_range && negative < pool;
    if (!in_range) {
      fail("{}: mined tuple {} names a frame outside the {} training frames: the file is corrupt",
           (*last / "mining.npy").string(), t, pool);
    }
  }
  model.load_checkpoint(*last / "model.pt");
  build_optimizer();
  torch::serialize::InputArchive archive;
  const fs::path optimizer_path = *last / "optimizer.pt";
  try {
    std::istringstream bytes(read_file(optimizer_path));
    archive.load_from(bytes);
    optimizer->load(archive);
  } catch (const c10::Error& error) {
    const std::string what = error.what_without_backtrace();
    fail("{} is not a readable optimiser state (truncated or corrupt: {})", optimizer_path.string(),
         what.substr(0, what.find('\n')).substr(0, 200));
  }
  at::Tensor generator_state;
  if (archive.try_read("cpu_generator_state", generator_state)) {
    auto generator = at::detail::getDefaultCPUGenerator();
    std::lock_guard<std::mutex> lock(generator.mutex());
    generator.set_state(generator_state);
  }
  order_rng.set_state(state.order_rng_state);
  if (model.lora() && !state.lora_dropout_rng_state.empty()) {
    model.lora()->set_dropout_rng_state(state.lora_dropout_rng_state);
    derive_rank_dropout_stream();
  }
  steps_table = read_table(run_dir / "steps.csv", kStepColumns);
  steps_table.drop_rows_after("step", static_cast<double>(state.global_step));
  epochs_table = read_table(run_dir / "epochs.csv", kEpochColumns);
  epochs_table.drop_rows_after("epoch", static_cast<double>(state.epoch - 1));
  spdlog::info("resuming from {}: epoch {}, step {} of the epoch, {} steps done", last->string(),
               state.epoch + 1, state.step_in_epoch, state.global_step);
}

Trainer::Trainer(const TrainerSettings& config, std::string config_text, fs::path run_dir,
                 data::FrameSet frames, const FrameSource& source,
                 std::size_t validation_session_frames, distributed::ProcessGroup* group)
    : impl_(std::make_unique<Impl>(config, std::move(config_text), std::move(run_dir),
                                   std::move(frames), source, validation_session_frames, group)) {}

Trainer::~Trainer() = default;

double Trainer::validate() {
  impl_->initialize_head();  // a NetVLAD head is usable only after its k-means
  return impl_->validate();
}

TrainSummary Trainer::run(bool resume, const std::atomic<bool>& stop, const TrainHooks& hooks) {
  Impl& m = *impl_;
  const TrainConfig& tc = m.tc;
  m.store = std::make_unique<CheckpointStore>(m.run_dir);
  if (resume) {
    m.resume_from_checkpoint();
  } else {
    if (m.store->link("last")) {
      fail("{} already holds checkpoints: continue it with `lidarpr train --resume {}`",
           m.run_dir.string(), m.run_dir.string());
    }
    m.initialize_head();
  }
  m.synchronize_parameters();
  if (m.writer()) m.events = std::make_unique<EventWriter>(m.run_dir / "tensorboard");
  const std::size_t batch_tuples = static_cast<std::size_t>(tc.batch_tuples);
  const std::size_t steps_per_epoch =
      (m.sampler->anchors().size() + batch_tuples - 1) / batch_tuples;
  const std::int64_t total_steps = static_cast<std::int64_t>(steps_per_epoch) * tc.epochs;
  TrainSummary summary;
  summary.best_recall = m.state.best_recall;
  summary.best_epoch = m.state.best_epoch;

  while (m.state.epoch < tc.epochs) {
    const int epoch = m.state.epoch;
    const auto epoch_start = Clock::now();
    EpochRecord record;
    record.epoch = epoch;
    if (m.state.step_in_epoch == 0) {
      m.state.order_rng_state = m.order_rng.state();
      if (mining_due(tc.mining, epoch)) {
        m.mine(epoch);
        record.mined_violating_share =
            static_cast<double>(m.mining.violating) /
            static_cast<double>(std::max<std::size_t>(1, m.mining.tuples.size()));
      }
    } else {
      m.order_rng.set_state(m.state.order_rng_state);
      if (m.state.mining_epoch == epoch) {  // mined before the interruption
        record.mined_violating_share =
            static_cast<double>(m.mining.violating) /
            static_cast<double>(std::max<std::size_t>(1, m.mining.tuples.size()));
      }
    }
    const EpochPlan plan = plan_epoch(*m.sampler, m.mining, tc.augment, epoch, m.order_rng);
    const std::size_t steps = plan.steps(batch_tuples);
    std::vector<std::vector<ImageRequest>> batches;
    std::vector<std::int64_t> step_tuples;
    batches.reserve(steps);
    const std::size_t per_tuple = 2 + static_cast<std::size_t>(tc.tuples.negatives);
    const std::size_t ranks = m.group != nullptr ? static_cast<std::size_t>(m.group->size()) : 1;
    const std::size_t rank = m.group != nullptr ? static_cast<std::size_t>(m.group->rank()) : 0;
    for (std::size_t s = 0; s < steps; ++s) {
      // Each rank loads its contiguous share of the step's tuples.
      std::vector<ImageRequest> images = plan.step_images(s, batch_tuples);
      const std::size_t count = images.size() / per_tuple;
      const std::size_t first = count * rank / ranks, last = count * (rank + 1) / ranks;
      batches.emplace_back(images.begin() + static_cast<std::ptrdiff_t>(first * per_tuple),
                           images.begin() + static_cast<std::ptrdiff_t>(last * per_tuple));
      step_tuples.push_back(static_cast<std::int64_t>(count));
    }

    // Epoch totals include the steps a resumed run did before its interruption.
    double loss_sum = 0.0, tuples_done = 0.0, violating_sum = 0.0;
    for (const auto& row : m.steps_table.rows()) {
      if (static_cast<int>(row[1]) != epoch) continue;
      loss_sum += row[3] * row[4];
      tuples_done += row[4];
      violating_sum += row[5];
    }

    const auto train_start = Clock::now();
    m.all_reduce_seconds = 0.0;
    double wait_seconds = 0.0;
    double session_tuples = 0.0;
    bool stop_requested = false;
    {
      BatchLoader loader(m.source, std::move(batches), m.state.step_in_epoch, tc.data.workers,
                         tc.data.prefetch_batches);
      ProgressBar bar(fmt::format("epoch {}/{}", epoch + 1, tc.epochs),
                      steps - m.state.step_in_epoch, m.config.output.progress,
                      m.config.output.progress_interval);
      const double session_tuples_before = tuples_done;
      for (std::size_t s = m.state.step_in_epoch; s < steps; ++s) {
        const auto step_start = Clock::now();
        auto batch = loader.next();
        LIDARPR_CHECK(batch.has_value(), "loader ended at step {} of {}", s, steps);
        StepRecord step = m.train_step(*batch, epoch, total_steps, step_tuples[s]);
        step.seconds = seconds_since(step_start);
        ++m.state.global_step;
        m.state.step_in_epoch = s + 1;
        step.global_step = m.state.global_step;
        step.step_in_epoch = s + 1;
        step.steps_in_epoch = steps;
        const double tuples = static_cast<double>(step.tuples);
        loss_sum += step.loss * tuples;
        violating_sum += static_cast<double>(step.violating);
        tuples_done += tuples;
        const double violating_share = static_cast<double>(step.violating) / tuples;
        const double rate = tuples / std::max(1e-9, step.seconds);
        m.steps_table.add_row({static_cast<double>(step.global_step), static_cast<double>(epoch),
                               static_cast<double>(s + 1), step.loss, tuples,
                               static_cast<double>(step.violating),
                               m.has_lora_group ? tc.optimizer.lora.lr * step.lr_factor : 0.0,
                               tc.optimizer.head.lr * step.lr_factor, rate, step.seconds});
        m.scalar("train/loss", step.global_step, step.loss);
        m.scalar("train/violating_share", step.global_step, violating_share);
        m.scalar("train/lr_factor", step.global_step, step.lr_factor);
        summary.steps.push_back(step);
        const double elapsed = seconds_since(train_start);
        bar.set_status(fmt::format("loss {:.4f} | {:.1f} tuples/s | data wait {:.0f}%", step.loss,
                                   (tuples_done - session_tuples_before) / std::max(1e-9, elapsed),
                                   100.0 * loader.wait_seconds() / std::max(1e-9, elapsed)));
        bar.advance();
        if (hooks.after_step) hooks.after_step(step);
        // Every rank stops at the same step when any of them was asked to.
        const bool stop_now = m.group != nullptr
                                  ? m.group->any(stop.load(), "sharing the stop request")
                                  : stop.load();
        if (stop_now) {
          stop_requested = true;
          break;
        }
      }
      bar.finish();
      wait_seconds = loader.wait_seconds();
      session_tuples = tuples_done - session_tuples_before;
    }
    const double train_seconds = seconds_since(train_start);
    summary.global_step = m.state.global_step;
    if (stop_requested && m.state.step_in_epoch < steps) {
      m.save(false, summary);
      summary.interrupted = true;
      if (m.writer())
        spdlog::warn(
            "interrupted at epoch {}, step {}/{}: saved {}; continue with `lidarpr train --resume "
            "{}`",
            epoch + 1, m.state.step_in_epoch, steps, summary.last_checkpoint.string(),
            m.run_dir.string());
      return summary;
    }

    record.steps = steps;
    record.loss = loss_sum / std::max(1.0, tuples_done);
    record.violating_share = violating_sum / std::max(1.0, tuples_done);
    record.data_wait_share = wait_seconds / std::max(1e-9, train_seconds);
    record.tuples_per_second = session_tuples / std::max(1e-9, train_seconds);
    bool is_best = false;
    const bool validate_now = (epoch + 1) % tc.validation.every == 0 || epoch + 1 == tc.epochs;
    if (!m.validation_frames.empty() && validate_now) {
      record.recall_at_1 = m.validate();
      if (record.recall_at_1 > m.state.best_recall) {
        is_best = true;
        spdlog::info(
            "epoch {}: validation Recall@1 {:.4f} beats the best so far ({}): `best` is now this "
            "epoch",
            epoch + 1, record.recall_at_1,
            m.state.best_recall < 0
                ? std::string("none")
                : fmt::format("{:.4f} at epoch {}", m.state.best_recall, m.state.best_epoch + 1));
        m.state.best_recall = record.recall_at_1;
        m.state.best_epoch = epoch;
      } else {
        spdlog::info("epoch {}: validation Recall@1 {:.4f}, `best` stays epoch {} ({:.4f})",
                     epoch + 1, record.recall_at_1, m.state.best_epoch + 1, m.state.best_recall);
      }
    } else if (m.validation_frames.empty()) {
      is_best = true;  // no validation: best follows last
      m.state.best_epoch = epoch;
    }
    record.seconds = seconds_since(epoch_start);
    m.state.epoch = epoch + 1;
    m.state.step_in_epoch = 0;
    m.state.order_rng_state = m.order_rng.state();
    m.epochs_table.add_row({static_cast<double>(epoch), static_cast<double>(m.state.global_step),
                            record.loss, record.violating_share, record.mined_violating_share,
                            record.recall_at_1, record.data_wait_share, record.tuples_per_second,
                            record.seconds});
    m.scalar("epoch/loss", m.state.global_step, record.loss);
    m.scalar("epoch/violating_share", m.state.global_step, record.violating_share);
    if (record.mined_violating_share >= 0)
      m.scalar("epoch/mined_violating_share", m.state.global_step, record.mined_violating_share);
    if (record.recall_at_1 >= 0)
      m.scalar("val/recall_at_1", m.state.global_step, record.recall_at_1);
    m.scalar("epoch/data_wait_share", m.state.global_step, record.data_wait_share);
    m.scalar("epoch/tuples_per_s", m.state.global_step, record.tuples_per_second);
    const double all_reduce_share = m.all_reduce_seconds / std::max(1e-9, train_seconds);
    if (m.group != nullptr)
      m.scalar("epoch/all_reduce_share", m.state.global_step, all_reduce_share);
    spdlog::info(
        "epoch {}/{}: loss {:.4f}, {:.1f}% of tuples violate the margin, {:.1f} tuples/s, data "
        "wait "
        "{:.1f}%{}{}",
        epoch + 1, tc.epochs, record.loss, 100.0 * record.violating_share, record.tuples_per_second,
        100.0 * record.data_wait_share,
        m.group != nullptr ? fmt::format(", all-reduce {:.1f}% ({} ranks)",
                                         100.0 * all_reduce_share, m.group->size())
                           : std::string(),
        record.recall_at_1 >= 0 ? fmt::format(", val Recall@1 {:.4f}", record.recall_at_1)
                                : std::string());
    m.save(is_best, summary);
    summary.epochs.push_back(record);
    summary.epochs_completed = m.state.epoch;
    summary.best_recall = m.state.best_recall;
    summary.best_epoch = m.state.best_epoch;
    if (stop_requested) {
      summary.interrupted = m.state.epoch < tc.epochs;
      if (summary.interrupted && m.writer()) {
        spdlog::warn(
            "interrupted after epoch {}: saved {}; continue with `lidarpr train --resume {}`",
            epoch + 1, summary.last_checkpoint.string(), m.run_dir.string());
      }
      return summary;
    }
  }
  summary.epochs_completed = m.state.epoch;
  summary.global_step = m.state.global_step;
  m.fit_whitening_into_checkpoints();
  if (const auto best = m.store->link("best")) summary.best_checkpoint = *best;
  if (const auto last = m.store->link("last")) summary.last_checkpoint = *last;
  return summary;
}

}  // namespace lidarpr::train
