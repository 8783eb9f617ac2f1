#pragma once
/// \file
/// YAML binding of the model module's ModelConfig (section `model`).

#include <regex>
#include <string>

#include "config/schema.h"
#include "model/model_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<model::LoraConfig> {
  static void describe(Fields<model::LoraConfig>& f) {
    using C = model::LoraConfig;
    f.add("enabled", &C::enabled, "train LoRA adapters on the backbone (off: backbone frozen)");
    f.add("rank", &C::rank, "LoRA rank r").range(1, 4096);
    f.add("alpha", &C::alpha, "LoRA scale numerator (update scaled by alpha / rank)")
        .greater_than(0.0);
    f.add("dropout", &C::dropout, "probability of dropping an input feature of the update")
        .check([](double p) { return p >= 0.0 && p < 1.0; }, "in [0, 1)");
    f.add("targets", &C::targets,
          "regex searched in backbone submodule names (Linear layers and the patch-embedding "
          "convolution)")
        .check(
            [](const std::string& pattern) {
              if (pattern.empty()) return false;
              try {
                std::regex compiled(pattern);
              } catch (const std::regex_error&) {
                return false;
              }
              return true;
            },
            "a non-empty valid ECMAScript regular expression");
  }
};

template <>
struct SchemaOf<model::NetVladConfig> {
  static void describe(Fields<model::NetVladConfig>& f) {
    using C = model::NetVladConfig;
    f.add("clusters", &C::clusters, "number of NetVLAD clusters K").range(1, 4096);
    f.add("kmeans_iterations", &C::kmeans_iterations,
          "Lloyd iterations of the k-means initialisation")
        .range(1, 1000);
    f.add("kmeans_samples_per_image", &C::kmeans_samples_per_image,
          "patch features drawn per image for the k-means initialisation")
        .range(1, 1000000);
  }
};

template <>
struct SchemaOf<model::GemConfig> {
  static void describe(Fields<model::GemConfig>& f) {
    using C = model::GemConfig;
    f.add("p", &C::p, "initial GeM exponent").range(1.0, 100.0);
    f.add("learn_p", &C::learn_p, "train the GeM exponent");
  }
};

template <>
struct SchemaOf<model::HeadConfig> {
  static void describe(Fields<model::HeadConfig>& f) {
    using C = model::HeadConfig;
    f.add_enum("type", &C::type, model::head_type_names().pairs(), "descriptor head");
    f.add("netvlad", &C::netvlad, "NetVLAD head (type netvlad)");
    f.add("gem", &C::gem, "GeM pooling head (type gem)");
    f.add("whitening_dim", &C::whitening_dim,
          "PCA-whitening output dimension fitted on training descriptors (0 = off)")
        .min(0);
  }
};

template <>
struct SchemaOf<model::ModelConfig> {
  static void describe(Fields<model::ModelConfig>& f) {
    using C = model::ModelConfig;
    f.add("backbone", &C::backbone, "TorchScript DINOv3 file written by scripts/export_dinov3.py")
        .non_empty();
    f.add("device", &C::device, "auto, cpu, cuda or cuda:N")
        .check(
            [](const std::string& d) {
              if (d == "auto" || d == "cpu" || d == "cuda") return true;
              if (d.rfind("cuda:", 0) != 0 || d.size() == 5) return false;
              for (std::size_t i = 5; i < d.size(); ++i) {
                if (d[i] < '0' || d[i] > '9') return false;
              }
              return true;
            },
            "auto, cpu, cuda or cuda:N");
    f.add("input_channels", &C::input_channels,
          "channels of the projection tensors (1 replicated, 3 as is, others via a learned 1x1 "
          "conv)")
        .range(1, 64);
    f.add("batch_size", &C::batch_size, "images per forward pass when computing descriptors")
        .range(1, 4096);
    f.add("autocast", &C::autocast, "mixed precision for descriptors on CUDA");
    f.add_enum(
        "autocast_dtype", &C::autocast_dtype,
        {{"bfloat16", model::AutocastType::kBFloat16}, {"float16", model::AutocastType::kFloat16}},
        "precision of CUDA autocast (descriptors and train.autocast); float16 has no "
        "loss scaling, bfloat16 needs none");
    f.add("lora", &C::lora, "LoRA adapters on the backbone");
    f.add("head", &C::head, "descriptor head");
  }
};

}  // namespace lidarpr::config
