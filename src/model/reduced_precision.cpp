#include "model/reduced_precision.h"

#include <ATen/Context.h>
#include <ATen/core/dispatch/Dispatcher.h>
#include <torch/csrc/jit/ir/ir.h>
#include <torch/torch.h>

#include <set>

#include "core/error.h"
#include "model/autocast_scope.h"

namespace lidarpr::model {

namespace {

/// The copy's attribute holding a layer's prepacked int8 weight.
constexpr const char* kPackedWeight = "_lidarpr_int8_weight";

/// The forward graph of `layer`'s class type (shared by the instances of the type).
std::shared_ptr<torch::jit::Graph> forward_graph(const torch::jit::Module& layer) {
  return layer.get_method("forward").graph();
}

/// The one aten::linear of `graph` whose weight is self.weight, or nullptr when there is
/// none or more than one (not a Linear layer).
torch::jit::Node* weight_product(torch::jit::Graph& graph) {
  static const auto linear = c10::Symbol::fromQualString("aten::linear");
  torch::jit::Value* self = graph.inputs().at(0);
  torch::jit::Node* found = nullptr;
  for (torch::jit::Node* node : graph.nodes()) {
    if (node->kind() != linear) continue;
    const torch::jit::Node* weight = node->input(1)->node();
    if (weight->kind() == c10::prim::GetAttr && weight->input(0) == self &&
        weight->s(c10::attr::name) == "weight") {
      if (found != nullptr) return nullptr;
      found = node;
    }
  }
  return found;
}

/// Whether the bias of `product` is self.bias as it is (nn.Linear), which the prepacked
/// weight can carry, rather than a value the forward computes (LinearKMaskedBias) or None.
bool bias_is_attribute(const torch::jit::Node* product) {
  const torch::jit::Node* bias = product->input(2)->node();
  return bias->kind() == c10::prim::GetAttr &&
         bias->input(0) == product->owningGraph()->inputs().at(0) &&
         bias->s(c10::attr::name) == "bias" &&
         product->input(2)->type()->kind() == c10::TypeKind::TensorType;
}

/// The weight product of `module` when it is a Linear layer (a 2-D weight its forward
/// multiplies by), else nullptr.
const torch::jit::Node* linear_product_of(const torch::jit::Module& module) {
  if (!module.hasattr("weight") || !module.attr("weight").isTensor()) return nullptr;
  if (module.attr("weight").toTensor().dim() != 2 || !module.find_method("forward")) {
    return nullptr;
  }
  return weight_product(*forward_graph(module));
}

/// Rewrites `y = aten::linear(x, self.weight, bias)` into
/// `y = quantized::linear_dynamic(x, self._lidarpr_int8_weight, reduce_range)`, followed by
/// a float32 `+ bias` unless the prepacked weight carries self.bias (bias_is_attribute): a
/// bias computed in the forward (LinearKMaskedBias) keeps its arithmetic. The attribute
/// must already be registered on the type.
void rewrite_to_dynamic_int8(torch::jit::Graph& graph, bool reduce_range) {
  torch::jit::Node* product = weight_product(graph);
  const bool packed_bias = bias_is_attribute(product);
  torch::jit::WithInsertPoint insert_before(product);
  torch::jit::Value* packed = graph.insertGetAttr(graph.inputs().at(0), kPackedWeight);
  torch::jit::Value* reduce = graph.insertConstant(reduce_range);
  // The product takes float32 only; under autocast the input may come from a bf16 matrix
  // product (the attention's output). A no-op for a float32 input.
  torch::jit::Value* input = graph.insert(c10::aten::to, {product->input(0), at::kFloat});
  torch::jit::Value* out = graph.insert(c10::Symbol::fromQualString("quantized::linear_dynamic"),
                                        {input, packed, reduce});
  torch::jit::Value* bias = product->input(2);
  if (!packed_bias && bias->type()->kind() != c10::TypeKind::NoneType) {
    out = graph.insert(c10::aten::add, {out, bias});
  }
  product->output()->replaceAllUsesWith(out);
  product->destroy();
}

/// Symmetric per-output-channel int8 of `weight` [out, in], prepacked with `bias` (a
/// float32 tensor or None) for the quantized engine in use (onednn on Debian's LibTorch, fbgemm on
/// the official x86 builds).
c10::IValue prepack_int8(const at::Tensor& weight, const c10::IValue& bias) {
  const auto w = weight.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  const auto scales =
      (std::get<0>(w.abs().max(1)) / 127.0).clamp_min(1e-12).to(torch::kFloat64).contiguous();
  const auto zero_points = torch::zeros({w.size(0)}, torch::kLong);
  const auto quantized = at::quantize_per_channel(w, scales, zero_points, 0, at::kQInt8);
  static const auto prepack =
      c10::Dispatcher::singleton().findSchemaOrThrow("quantized::linear_prepack", "");
  torch::jit::Stack stack{quantized, bias};
  prepack.callBoxed(&stack);
  return stack.back();
}

void require_quantized_engine(const std::filesystem::path& origin) {
  const auto engine = at::globalContext().qEngine();
  if (engine == at::QEngine::NoQEngine) {
    fail(
        "model.precision int8 for backbone '{}': this LibTorch has no quantized engine (fbgemm, "
        "onednn or qnnpack); use fp32 or bf16",
        origin.string());
  }
}

/// Whether the CPU multiplies bfloat16 natively (AVX512-BF16); elsewhere oneDNN emulates it,
/// slower than float32.
bool cpu_has_bf16_units() {
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
  return __builtin_cpu_supports("avx512bf16");
#else
  return false;
#endif
}

}  // namespace

ReducedPrecisionBackbone::ReducedPrecisionBackbone(const torch::jit::Module& fp32,
                                                   Precision precision, const c10::Device& device,
                                                   const std::filesystem::path& origin)
    : precision_(precision), device_(device) {
  LIDARPR_CHECK(precision != Precision::kFloat32,
                "ReducedPrecisionBackbone is for bf16 or int8, not fp32");
  if (precision == Precision::kInt8) {
    if (!device.is_cpu()) {
      fail(
          "model.precision int8 runs on the CPU only (LibTorch's dynamic quantized Linear has no "
          "{} kernel): set model.device cpu, or model.precision bf16 on {}",
          device.str(), device.str());
    }
    require_quantized_engine(origin);
  }
  // int8 leaves the attention's two products (a fifth of ViT-S's arithmetic at 256x256) to
  // autocast: bf16 where the CPU multiplies bf16 natively, float32 where bf16 is emulated.
  autocast_ =
      precision == Precision::kBFloat16 || (precision == Precision::kInt8 && cpu_has_bf16_units());
  // clone(inplace = true): new class types, the same tensors.
  copy_ = fp32.clone(/*inplace=*/true);
  copy_.eval();
  std::map<std::string, torch::jit::Module> sources;
  for (const auto& item : fp32.named_modules()) sources.emplace(item.name, item.value);
  for (const auto& item : copy_.named_modules()) {
    if (item.name.empty()) continue;
    const torch::jit::Node* product = linear_product_of(item.value);
    if (product == nullptr) {
      if (item.value.hasattr("weight") && item.value.attr("weight").isTensor()) {
        mirrored_.push_back(Mirrored{sources.at(item.name), item.value});
      }
      continue;
    }
    layers_.push_back(
        Layer{item.name, sources.at(item.name), item.value, bias_is_attribute(product)});
  }
  if (layers_.empty()) {
    fail("model.precision {}: backbone '{}' has no Linear layer to run in reduced precision",
         precision_names().name(precision), origin.string());
  }
  // Types are shared by instances: the attribute is registered on every instance, each
  // type's graph rewritten once.
  std::set<torch::jit::Graph*> rewritten;
  const bool reduce_range = at::globalContext().qEngine() == at::QEngine::FBGEMM;
  for (auto& layer : layers_) {
    derive(layer);
    if (precision_ != Precision::kInt8) continue;
    const auto graph = forward_graph(layer.copy);
    if (rewritten.insert(graph.get()).second) rewrite_to_dynamic_int8(*graph, reduce_range);
  }
}

void ReducedPrecisionBackbone::derive(Layer& layer) {
  const at::Tensor weight = layer.source.attr("weight").toTensor();
  layer.derived_from = weight.unsafeGetTensorImpl();
  layer.derived_version = weight._version();
  torch::NoGradGuard no_grad;
  if (precision_ == Precision::kBFloat16) {
    layer.copy.setattr("weight", weight.detach().to(torch::kBFloat16).contiguous());
    return;
  }
  const c10::IValue bias =
      layer.packs_bias
          ? c10::IValue(layer.source.attr("bias").toTensor().detach().to(torch::kFloat32))
          : c10::IValue();
  const c10::IValue packed = prepack_int8(weight, bias);
  layer.copy.register_attribute(kPackedWeight, packed.type(), packed);
  // The rewritten forward no longer reads the float32 weight: released, not kept twice.
  layer.copy.setattr("weight", torch::empty({0}, weight.options()));
}

std::size_t ReducedPrecisionBackbone::refresh() {
  for (auto& layer : mirrored_) {
    const at::Tensor weight = layer.source.attr("weight").toTensor();
    if (weight.unsafeGetTensorImpl() != layer.copy.attr("weight").toTensor().unsafeGetTensorImpl())
      layer.copy.setattr("weight", weight);
  }
  std::size_t changed = 0;
  for (auto& layer : layers_) {
    const at::Tensor weight = layer.source.attr("weight").toTensor();
    if (weight.unsafeGetTensorImpl() == layer.derived_from &&
        weight._version() == layer.derived_version) {
      continue;
    }
    derive(layer);
    ++changed;
  }
  return changed;
}

c10::IValue ReducedPrecisionBackbone::forward_tokens(const at::Tensor& images) {
  AutocastScope scope(autocast_, AutocastType::kBFloat16, device_.type());
  return copy_.get_method("forward_tokens")({images});
}

std::vector<std::string> ReducedPrecisionBackbone::layer_names() const {
  std::vector<std::string> names;
  for (const auto& layer : layers_) names.push_back(layer.name);
  return names;
}

}  // namespace lidarpr::model
