#include "model/lora.h"

#include <cmath>
#include <regex>

#include "core/error.h"
#include "model/seeded_tensors.h"

namespace lidarpr::model {

LoraAdapters::LoraAdapters(torch::jit::Module module, const LoraConfig& config, Rng rng)
    : scale_(config.alpha / config.rank),
      dropout_(config.dropout),
      dropout_rng_(rng.derive("dropout")) {
  if (config.rank <= 0) fail("model.lora.rank is {}, expected >= 1", config.rank);
  std::regex pattern;
  try {
    pattern = std::regex(config.targets);
  } catch (const std::regex_error& error) {
    fail("model.lora.targets '{}' is not a valid regular expression: {}", config.targets,
         error.what());
  }
  Rng init_rng = rng.derive("A");
  std::uint64_t index = 0;
  for (const auto& item : module.named_modules()) {
    if (item.name.empty() || !std::regex_search(item.name, pattern)) continue;
    torch::jit::Module sub = item.value;
    if (!sub.hasattr("weight") || !sub.attr("weight").isTensor()) continue;
    const at::Tensor weight = sub.attr("weight").toTensor();
    // Linear [out, in], or a convolution [out, in, kh, kw] (patch_embed.proj) adapted as the
    // linear map [out, in * kh * kw] it applies to each patch.
    if (weight.dim() != 2 && weight.dim() != 4) continue;
    Target target;
    target.name = item.name;
    target.module = sub;
    target.w0 = weight.detach().clone();
    const std::int64_t out = weight.size(0);
    const std::int64_t in = weight.numel() / out;
    const auto options = weight.options().dtype(torch::kFloat32);
    // Kaiming-uniform with a = sqrt(5), the bound LoRA's reference code uses for A.
    Rng target_rng = init_rng.derive(index++);
    target.a =
        uniform_tensor({config.rank, in}, 1.0 / std::sqrt(static_cast<double>(in)), target_rng)
            .to(options.device())
            .requires_grad_(true);
    target.b = torch::zeros({out, config.rank}, options).requires_grad_(true);
    targets_.push_back(std::move(target));
  }
  if (targets_.empty()) {
    fail(
        "model.lora.targets '{}' matches no Linear or convolution layer of the backbone (they are "
        "named like blocks.0.attn.qkv, blocks.0.attn.proj, blocks.0.mlp.fc1, blocks.0.mlp.fc2, "
        "patch_embed.proj)",
        config.targets);
  }
}

at::Tensor LoraAdapters::dropout_mask(std::int64_t in_features, const at::Tensor& like) {
  // Dropping input features of B A x is the same as zeroing columns of A; the mask is shared
  // by the tokens of one forward pass. Drawn from the seeded stream, so a seed reproduces it.
  auto mask = torch::empty({1, in_features}, torch::kFloat32);
  float* data = mask.data_ptr<float>();
  const float keep = static_cast<float>(1.0 / (1.0 - dropout_));
  for (std::int64_t i = 0; i < in_features; ++i)
    data[i] = dropout_rng_.bernoulli(dropout_) ? 0.0f : keep;
  return mask.to(like.device());
}

void LoraAdapters::apply(bool training) {
  if (merged_) return;
  for (auto& target : targets_) {
    at::Tensor a = target.a;
    if (training && dropout_ > 0.0) a = a * dropout_mask(a.size(1), a);
    target.module.setattr("weight",
                          target.w0 + scale_ * torch::matmul(target.b, a).view_as(target.w0));
  }
}

void LoraAdapters::merge() {
  std::vector<std::int64_t> versions;
  for (const auto& target : targets_) {
    versions.push_back(target.a._version());
    versions.push_back(target.b._version());
  }
  if (merged_ && versions == merged_versions_) return;
  merged_versions_ = std::move(versions);
  torch::NoGradGuard no_grad;
  for (auto& target : targets_) {
    target.module.setattr(
        "weight",
        (target.w0 + scale_ * torch::matmul(target.b, target.a).view_as(target.w0)).detach());
  }
  merged_ = true;
}

std::vector<at::Tensor> LoraAdapters::parameters() const {
  std::vector<at::Tensor> out;
  for (const auto& target : targets_) {
    out.push_back(target.a);
    out.push_back(target.b);
  }
  return out;
}

std::vector<std::pair<std::string, at::Tensor>> LoraAdapters::named_parameters() const {
  std::vector<std::pair<std::string, at::Tensor>> out;
  for (const auto& target : targets_) {
    out.emplace_back(target.name + ".lora_A", target.a);
    out.emplace_back(target.name + ".lora_B", target.b);
  }
  return out;
}

std::vector<std::string> LoraAdapters::target_names() const {
  std::vector<std::string> out;
  for (const auto& target : targets_) out.push_back(target.name);
  return out;
}

const at::Tensor& LoraAdapters::original_weight(const std::string& name) const {
  for (const auto& target : targets_) {
    if (target.name == name) return target.w0;
  }
  fail("no LoRA target named '{}'", name);
}

std::int64_t LoraAdapters::parameter_count() const {
  std::int64_t count = 0;
  for (const auto& target : targets_) count += target.a.numel() + target.b.numel();
  return count;
}

std::int64_t LoraAdapters::adapted_weight_count() const {
  std::int64_t count = 0;
  for (const auto& target : targets_) count += target.w0.numel();
  return count;
}

}  // namespace lidarpr::model
