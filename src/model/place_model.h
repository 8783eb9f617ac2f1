#pragma once
/// \file
/// The place-recognition model: projection images -> input adapter -> ImageNet
/// normalisation -> DINOv3 backbone (+ LoRA) -> head -> (PCA-whitening) -> L2-normalised
/// descriptor. This is the API the trainer and the evaluation use.
///
/// Trainable parameter groups: lora_parameters() (LoRA A and B) and head_parameters()
/// (head and input adapter); the backbone is frozen. Checkpoints hold only those, plus the
/// whitening, the backbone's identity and the config keys that shape them.

#include <ATen/core/Tensor.h>
#include <c10/core/Device.h>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/rng.h"
#include "model/backbone_types.h"
#include "model/model_config.h"

namespace lidarpr::model {

class Backbone;
class Head;
class LoraAdapters;

/// Parameter counts, as reported to users (the paper: LoRA takes 84M trainable to 12M).
struct ParameterCounts {
  std::int64_t backbone = 0;      ///< Frozen backbone parameters
  std::int64_t lora_adapted = 0;  ///< Weights of the Linear layers LoRA adapts
  std::int64_t lora = 0;          ///< Trainable LoRA parameters, r * (in + out) per layer
  std::int64_t head = 0;          ///< Trainable head parameters
  std::int64_t adapter = 0;       ///< Trainable input-adapter parameters (1x1 conv)
  std::int64_t trainable() const { return lora + head + adapter; }
};

/// Up to `count` frame indices of [0, total), evenly spread (i * total / count): the frames
/// whose patch features initialise a NetVLAD head.
std::vector<std::size_t> evenly_spread(std::size_t total, std::size_t count);

class PlaceModel {
 public:
  /// Loads and checks config.backbone on config.device; LoRA A drawn from `seed`.
  PlaceModel(const ModelConfig& config, std::uint64_t seed);
  ~PlaceModel();
  PlaceModel(PlaceModel&&) noexcept;
  PlaceModel& operator=(PlaceModel&&) noexcept;

  const ModelConfig& config() const;
  const BackboneInfo& backbone_info() const;
  c10::Device device() const;
  /// "netvlad", "mean_std", "gem" or "cls".
  std::string head_kind() const;
  /// D of the descriptors (after whitening when it is fitted).
  std::int64_t descriptor_dim() const;
  ParameterCounts parameter_counts() const;

  std::vector<at::Tensor> lora_parameters() const;  ///< Empty when LoRA is off
  std::vector<at::Tensor> head_parameters() const;  ///< Head and input adapter

  /// Training mode: LoRA dropout on, LoRA weights re-parameterised each forward.
  void train(bool on = true);
  void eval() { train(false); }
  bool is_training() const;

  /// images: [B, C, H, W] float32 in [0, 1], C = config.input_channels, H and W multiples of
  /// the patch size (16). Returns [B, D] on device() with autograd history (for training).
  at::Tensor forward(const at::Tensor& images);

  /// Descriptors without gradients, in eval mode with merged LoRA, config.batch_size
  /// images per pass (autocast on CUDA when config.autocast): [B, D] float32 on the CPU.
  /// The training mode is restored afterwards.
  at::Tensor describe(const at::Tensor& images);

  /// describe() of `count` images [count, channels, height, width] float32 that lie
  /// row-major at `pixels` (read in place, not copied), written row-major to `out`
  /// (count x descriptor_dim() floats), L2-normalised first when `l2_normalize`. The one
  /// pixels -> descriptor step of the trainer's banks, `lidarpr export` and the online
  /// recognizer, so the three give the same descriptor for the same image.
  void describe_into(const float* pixels, std::int64_t count, std::int64_t channels,
                     std::int64_t height, std::int64_t width, float* out, bool l2_normalize);

  /// Backbone tokens (no gradients, no dropout) of `images` (as forward()), on device().
  BackboneTokens features(const at::Tensor& images);

  /// Up to config.head.netvlad.kmeans_samples_per_image patch features of each image,
  /// positions drawn from `rng` without replacement: [B * S, C] float32 on the CPU.
  at::Tensor sample_patch_features(const at::Tensor& images, Rng& rng);

  /// True while a NetVLAD head waits for initialize_head().
  bool head_needs_initialization() const;
  /// NetVLAD: k-means over local features [N, C] (e.g. concatenated
  /// sample_patch_features() of training frames) sets the clusters and the assignment.
  /// Other heads need no initialisation and reject the call.
  void initialize_head(const at::Tensor& local_features);
  /// The NetVLAD initialisation of every front end (trainer, `lidarpr export`, online
  /// recognizer): sample_patch_features() of each batch `next_images` returns ([B, C, H, W],
  /// any device) until it returns an undefined tensor, then initialize_head() on them all.
  /// The positions are drawn from `rng`; each front end passes its own stream, so runs of
  /// earlier versions reproduce.
  void initialize_head_from(const std::function<at::Tensor()>& next_images, Rng rng);

  /// Fits PCA-whitening to config.head.whitening_dim on training descriptors [N, D0] as
  /// returned by describe() before whitening; later descriptors are whitened.
  void fit_whitening(const at::Tensor& descriptors);
  bool whitening_fitted() const;

  /// What the model is trained on (recorded in checkpoints); empty until set, or after
  /// loading a checkpoint that does not record it.
  const ModelInput& input() const;
  void set_input(const ModelInput& input);

  /// Writes the trained parts, the backbone's path and checksum, the shaping config keys
  /// and input() to `path` atomically (temporary file + rename). Throws lidarpr::Error,
  /// writing nothing, when a trained tensor holds a non-finite value.
  void save_checkpoint(const std::filesystem::path& path) const;
  /// Restores a checkpoint written by save_checkpoint (and its input()); fails naming the
  /// file and the difference when it was made for another backbone or another
  /// head/LoRA/adapter config, or when a tensor holds a non-finite value.
  void load_checkpoint(const std::filesystem::path& path);

  /// Parts, for tests and tools.
  Backbone& backbone();
  Head& head();
  LoraAdapters* lora();  ///< nullptr when LoRA is off

  /// Opaque internals (place_model_impl.h), shared by the module's own sources.
  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

/// After load_checkpoint(`checkpoint`): throws lidarpr::Error naming the file when the
/// checkpoint records that it was trained on other images than `expected` (another
/// projection kind or other projection / preprocessing settings); warns when it records
/// nothing (written before checkpoints carried it).
void require_trained_on(const PlaceModel& model, const ModelInput& expected,
                        const std::filesystem::path& checkpoint);

/// The model.pt of a checkpoint given as the file itself or as a checkpoint folder of
/// `lidarpr train` (<run>/checkpoints/best -> ckpt-<step>/ holding model.pt). Throws
/// lidarpr::Error naming the path when neither exists.
std::filesystem::path checkpoint_file(const std::filesystem::path& checkpoint);

}  // namespace lidarpr::model
