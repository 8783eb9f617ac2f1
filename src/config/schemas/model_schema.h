#pragma once
/// \file
/// YAML binding of the model module's ModelConfig (section `model`).

#include <algorithm>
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
struct SchemaOf<model::MixVprConfig> {
  static void describe(Fields<model::MixVprConfig>& f) {
    using C = model::MixVprConfig;
    f.add("depth", &C::depth, "Feature-Mixer blocks L (MixVPR's 4096-D model: 4)").range(1, 64);
    f.add("mlp_ratio", &C::mlp_ratio,
          "hidden width of a mixer's MLP as a multiple of the h w patch tokens")
        .greater_than(0.0)
        .max(64.0);
    f.add("out_channels", &C::out_channels, "d: channels of the channel-wise projection")
        .range(1, 65536);
    f.add("out_rows", &C::out_rows, "r: rows of the row-wise projection (D = d r)").range(1, 4096);
  }
};

template <>
struct SchemaOf<model::SaladConfig> {
  static void describe(Fields<model::SaladConfig>& f) {
    using C = model::SaladConfig;
    f.add("clusters", &C::clusters, "m: clusters (fewer than the image's patch tokens)")
        .range(1, 4096);
    f.add("cluster_dim", &C::cluster_dim, "l: channels of a cluster's aggregated features")
        .range(1, 4096);
    f.add("token_dim", &C::token_dim, "g: channels of the projected CLS token (D = g + l m)")
        .range(1, 65536);
    f.add("hidden", &C::hidden, "hidden width of the score, feature and token MLPs")
        .range(1, 65536);
    f.add("iterations", &C::iterations, "Sinkhorn iterations of the optimal transport")
        .range(1, 1000);
    f.add("dropout", &C::dropout, "dropout in the score and feature MLPs while training")
        .check([](double p) { return p >= 0.0 && p < 1.0; }, "in [0, 1)");
    f.add("dust_bin", &C::dust_bin, "initial dust-bin score z (learned)").range(-100.0, 100.0);
  }
};

template <>
struct SchemaOf<model::BoqConfig> {
  static void describe(Fields<model::BoqConfig>& f) {
    using C = model::BoqConfig;
    f.add("proj_channels", &C::proj_channels, "P: token channels inside the blocks").range(1, 8192);
    f.add("queries", &C::queries, "Q: learned queries per block").range(1, 4096);
    f.add("layers", &C::layers, "L: BoQ blocks").range(1, 64);
    f.add("row_dim", &C::row_dim, "R: rows of the final linear reduction (D = P R)").range(1, 4096);
    f.add("attention_heads", &C::attention_heads,
          "heads of every attention; 0 = proj_channels / 64 (at least 1)")
        .range(0, 1024);
    f.check(
        "attention_heads",
        [](const C& c) {
          const int heads =
              c.attention_heads > 0 ? c.attention_heads : std::max(1, c.proj_channels / 64);
          return c.proj_channels % heads == 0;
        },
        "a count that divides proj_channels");
  }
};

template <>
struct SchemaOf<model::HeadConfig> {
  static void describe(Fields<model::HeadConfig>& f) {
    using C = model::HeadConfig;
    f.add_enum("type", &C::type, model::head_type_names().pairs(), "descriptor head");
    f.add("netvlad", &C::netvlad, "NetVLAD head (type netvlad)");
    f.add("gem", &C::gem, "GeM pooling head (type gem)");
    f.add("mixvpr", &C::mixvpr, "MixVPR feature-mixing head (type mixvpr; Ali-bey et al. 2023)");
    f.add("salad", &C::salad, "SALAD optimal-transport head (type salad; Izquierdo & Civera 2024)");
    f.add("boq", &C::boq, "Bag-of-Queries head (type boq; Ali-bey et al. 2024)");
    using model::HeadType;
    const auto with_type = [&f](const char* key, HeadType type) {
      f.only_with(
          key, [type](const C& c) { return c.type == type; },
          fmt::format("with model.head.type {}", model::head_type_names().name(type)));
    };
    with_type("mixvpr", HeadType::kMixVpr);
    with_type("salad", HeadType::kSalad);
    with_type("boq", HeadType::kBoq);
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
    f.add("threads", &C::threads,
          "cores of the model's arithmetic, process-wide, across LibTorch's intra-op pool and "
          "OpenBLAS's (model/compute_threads.h); 0 = LibTorch's default")
        .range(0, 1024);
    f.add("autocast", &C::autocast, "mixed precision for descriptors on CUDA");
    f.add_enum(
        "autocast_dtype", &C::autocast_dtype,
        {{"bfloat16", model::AutocastType::kBFloat16}, {"float16", model::AutocastType::kFloat16}},
        "precision of CUDA autocast (descriptors and train.autocast); float16 has no "
        "loss scaling, bfloat16 needs none");
    f.add_enum("precision", &C::precision, model::precision_names().pairs(),
               "arithmetic of the backbone's Linear layers when describing (export, eval, the "
               "online recognizer; training stays fp32): bf16 (autocast, CPU or CUDA) or int8 "
               "(dynamic quantization, CPU); named in the describer, so maps and thresholds of "
               "one precision are refused by another");
    f.add("lora", &C::lora, "LoRA adapters on the backbone");
    f.add("head", &C::head, "descriptor head");
  }
};

}  // namespace lidarpr::config
