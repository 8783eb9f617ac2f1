#include "model/backbone.h"

#include <torch/cuda.h>

#include <cctype>

#include "core/checksum.h"
#include "core/error.h"
#include "model/device.h"
#include "model/reduced_precision.h"

namespace lidarpr::model {

namespace {

std::string first_line(const std::string& text) {
  const auto end = text.find('\n');
  return end == std::string::npos ? text : text.substr(0, end);
}

std::string last_line(const std::string& text) {
  auto end = text.find_last_not_of("\n ");
  if (end == std::string::npos) return text;
  const auto start = text.rfind('\n', end);
  return text.substr(start == std::string::npos ? 0 : start + 1,
                     end + 1 - (start == std::string::npos ? 0 : start + 1));
}

[[noreturn]] void contract_error(const std::filesystem::path& path, const std::string& what) {
  fail(
      "backbone '{}' breaks the lidarpr backbone contract: {} (write it with "
      "scripts/export_dinov3.py)",
      path.string(), what);
}

std::int64_t int_attribute(const torch::jit::Module& module, const std::filesystem::path& path,
                           const std::string& name) {
  if (!module.hasattr(name)) contract_error(path, fmt::format("it has no attribute '{}'", name));
  const auto value = module.attr(name);
  if (!value.isInt()) contract_error(path, fmt::format("attribute '{}' is not an int", name));
  return value.toInt();
}

std::vector<double> float_list_attribute(const torch::jit::Module& module,
                                         const std::filesystem::path& path,
                                         const std::string& name) {
  if (!module.hasattr(name)) contract_error(path, fmt::format("it has no attribute '{}'", name));
  const auto value = module.attr(name);
  if (!value.isDoubleList())
    contract_error(path, fmt::format("attribute '{}' is not a list of floats", name));
  std::vector<double> out;
  for (double item : value.toDoubleList()) out.push_back(item);
  if (out.size() != 3) {
    contract_error(path,
                   fmt::format("attribute '{}' has {} values, expected 3 (RGB)", name, out.size()));
  }
  return out;
}

std::string shape_text(const at::Tensor& tensor) {
  std::vector<std::int64_t> sizes(tensor.sizes().begin(), tensor.sizes().end());
  return fmt::format("[{}]", fmt::join(sizes, ", "));
}

}  // namespace

c10::Device resolve_device(const std::string& spec) {
  if (spec == "cpu") return c10::Device(c10::kCPU);
  const bool cuda = torch::cuda::is_available();
  if (spec == "auto") return cuda ? c10::Device(c10::kCUDA, 0) : c10::Device(c10::kCPU);
  if (spec != "cuda" && spec.rfind("cuda:", 0) != 0) {
    fail("model.device is '{}', expected auto, cpu, cuda or cuda:N", spec);
  }
  if (!cuda) {
    fail(
        "model.device is '{}' but this LibTorch sees no CUDA device (a CPU-only build, or no "
        "driver); use 'cpu' or 'auto'",
        spec);
  }
  long index = 0;
  if (spec.size() > 5) {
    const std::string digits = spec.substr(5);
    for (char c : digits) {
      if (!std::isdigit(static_cast<unsigned char>(c)))
        fail("model.device is '{}', expected cuda:N", spec);
    }
    index = std::stol(digits);
  }
  const auto count = static_cast<long>(torch::cuda::device_count());
  if (index >= count) fail("model.device is '{}' but only {} CUDA device(s) exist", spec, count);
  return c10::Device(c10::kCUDA, static_cast<c10::DeviceIndex>(index));
}

Backbone::Backbone(const std::filesystem::path& path, const c10::Device& device) : device_(device) {
  info_.path = path;
  if (!std::filesystem::is_regular_file(path)) {
    fail(
        "backbone file '{}' does not exist (model.backbone); export one with "
        "scripts/export_dinov3.py --weights <dinov3.pth> or --random-init --preset vitb16",
        path.string());
  }
  try {
    module_ = torch::jit::load(path.string(), device);
  } catch (const c10::Error& error) {
    fail(
        "backbone '{}' is not a TorchScript file ({}); an official DINOv3 state_dict (.pth) "
        "must first be exported with scripts/export_dinov3.py",
        path.string(), first_line(error.what_without_backtrace()));
  }
  info_.checksum = checksum_file(path);
  info_.patch_size = int_attribute(module_, path, "patch_size");
  info_.embed_dim = int_attribute(module_, path, "embed_dim");
  info_.mean = float_list_attribute(module_, path, "mean");
  info_.std = float_list_attribute(module_, path, "std");
  if (!module_.hasattr("arch") || !module_.attr("arch").isString()) {
    contract_error(path, "it has no string attribute 'arch'");
  }
  info_.arch = module_.attr("arch").toStringRef();
  if (info_.patch_size <= 0 || info_.embed_dim <= 0) {
    contract_error(path, fmt::format("patch_size {} and embed_dim {} must be positive",
                                     info_.patch_size, info_.embed_dim));
  }
  for (double s : info_.std) {
    if (!(s > 0.0)) contract_error(path, fmt::format("attribute 'std' holds {}, expected > 0", s));
  }
  for (const auto& attribute : module_.named_attributes(/*recurse=*/false)) {
    if (attribute.name.rfind("pretrain_", 0) == 0 && attribute.value.isString()) {
      info_.provenance[attribute.name] = attribute.value.toStringRef();
    }
  }
  if (!module_.find_method("forward_tokens")) {
    contract_error(path, "it has no method forward_tokens(x) -> (cls, patch map)");
  }

  // Frozen: only LoRA and the head are trained. A non-finite weight (a diverged
  // pretraining, a damaged file) would turn every descriptor into NaN: refused here.
  for (auto parameter : module_.parameters()) {
    parameter.requires_grad_(false);
    info_.parameter_count += parameter.numel();
  }
  if (const auto bad = non_finite_parameters(module_); !bad.empty()) {
    fail(
        "backbone '{}' holds non-finite weights (NaN or infinity) in {} tensor(s), the first "
        "'{}': a diverged training or a damaged file; export or pretrain it again",
        path.string(), bad.size(), bad.front());
  }
  module_.eval();

  // Dummy forward on a non-square input: 2 x 3 patches.
  const std::int64_t p = info_.patch_size;
  torch::NoGradGuard no_grad;
  const auto dummy = torch::zeros({1, 3, 2 * p, 3 * p}, torch::TensorOptions().device(device));
  BackboneTokens tokens;
  try {
    tokens = forward(dummy);
  } catch (const c10::Error& error) {
    contract_error(path, fmt::format("forward_tokens on a [1, 3, {}, {}] input failed: {}", 2 * p,
                                     3 * p, first_line(error.what_without_backtrace())));
  } catch (const std::runtime_error& error) {
    // A Python-side exception in the scripted code (torch::jit::JITException): its last line
    // holds the error, the lines before it the TorchScript traceback.
    contract_error(path, fmt::format("forward_tokens on a [1, 3, {}, {}] input failed: {}", 2 * p,
                                     3 * p, last_line(error.what())));
  }
  const std::int64_t c = info_.embed_dim;
  if (tokens.cls.dim() != 2 || tokens.cls.size(0) != 1 || tokens.cls.size(1) != c) {
    contract_error(path,
                   fmt::format("the CLS token of a [1, 3, {}, {}] input has shape {}, expected "
                               "[1, {}]",
                               2 * p, 3 * p, shape_text(tokens.cls), c));
  }
  if (tokens.patch_map.dim() != 4 || tokens.patch_map.size(0) != 1 ||
      tokens.patch_map.size(1) != c || tokens.patch_map.size(2) != 2 ||
      tokens.patch_map.size(3) != 3) {
    contract_error(path,
                   fmt::format("the patch map of a [1, 3, {}, {}] input has shape {}, expected "
                               "[1, {}, 2, 3] (embed_dim, input / patch_size)",
                               2 * p, 3 * p, shape_text(tokens.patch_map), c));
  }
  if (tokens.patch_map.scalar_type() != at::kFloat) {
    contract_error(path, "the patch map is not float32");
  }
}

std::vector<std::string> non_finite_parameters(const torch::jit::Module& module) {
  std::vector<std::string> names;
  for (const auto& parameter : module.named_parameters()) {
    if (!torch::isfinite(parameter.value).all().item<bool>()) names.push_back(parameter.name);
  }
  return names;
}

Backbone::~Backbone() = default;
Backbone::Backbone(Backbone&&) noexcept = default;
Backbone& Backbone::operator=(Backbone&&) noexcept = default;

BackboneTokens Backbone::forward(const at::Tensor& images) {
  return tokens_of(module_.get_method("forward_tokens")({images}));
}

void Backbone::set_inference_precision(Precision precision) {
  if (precision == Precision::kFloat32) {
    reduced_.reset();
    return;
  }
  reduced_ = std::make_unique<ReducedPrecisionBackbone>(module_, precision, device_, info_.path);
}

Precision Backbone::inference_precision() const {
  return reduced_ ? reduced_->precision() : Precision::kFloat32;
}

BackboneTokens Backbone::infer(const at::Tensor& images) {
  if (!reduced_) return forward(images);
  reduced_->refresh();
  auto tokens = tokens_of(reduced_->forward_tokens(images));
  // The copy's outputs are float32 already (its norms run in float32); a backbone whose
  // last op autocasts would hand bf16 to the head, which is float32.
  return {tokens.cls.to(torch::kFloat32), tokens.patch_map.to(torch::kFloat32)};
}

BackboneTokens Backbone::tokens_of(const c10::IValue& output) const {
  if (!output.isTuple() || output.toTupleRef().elements().size() != 2) {
    contract_error(info_.path, "forward_tokens must return a tuple (cls, patch map)");
  }
  const auto& elements = output.toTupleRef().elements();
  if (!elements[0].isTensor() || !elements[1].isTensor()) {
    contract_error(info_.path, "forward_tokens must return two tensors");
  }
  return {elements[0].toTensor(), elements[1].toTensor()};
}

}  // namespace lidarpr::model
