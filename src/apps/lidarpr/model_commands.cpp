#include <fmt/format.h>

#include <string>

#include "apps/lidarpr/commands.h"
#include "core/checksum.h"
#include "model/place_model.h"

namespace lidarpr::app {
namespace {

/// Loads the backbone named by the config (checking its contract) and prints what the
/// model is made of: a quick check of an export and of a LoRA/head config before training.
void info(const ConfigArguments& arguments) {
  const auto loaded = load_config(arguments);
  const model::PlaceModel model(loaded.config.model, loaded.config.seed);
  const auto& backbone = model.backbone_info();
  const auto counts = model.parameter_counts();
  const auto& config = loaded.config.model;
  fmt::print("backbone      {}\n", backbone.path.string());
  fmt::print("  arch        {} (patch {}, embed_dim {}, checksum {})\n", backbone.arch,
             backbone.patch_size, backbone.embed_dim, hex64(backbone.checksum));
  fmt::print("  normalise   mean [{}], std [{}]\n", fmt::join(backbone.mean, ", "),
             fmt::join(backbone.std, ", "));
  fmt::print("  parameters  {} (frozen)\n", counts.backbone);
  // What made a `lidarpr pretrain` backbone; multi-line values indented under their name.
  for (const auto& [name, text] : backbone.provenance) {
    std::string value = text;
    while (!value.empty() && value.back() == '\n') value.pop_back();
    std::string indented;
    for (const char c : value)
      indented += c == '\n' ? std::string("\n                ") : std::string(1, c);
    fmt::print("  {:<13} {}\n", name.substr(std::string("pretrain_").size()), indented);
  }
  fmt::print("device        {}\n", model.device().str());
  if (config.lora.enabled) {
    fmt::print("lora          r {}, alpha {}, dropout {}, targets '{}'\n", config.lora.rank,
               config.lora.alpha, config.lora.dropout, config.lora.targets);
    fmt::print("  parameters  {} trainable, adapting {} weights\n", counts.lora,
               counts.lora_adapted);
  } else {
    fmt::print("lora          off\n");
  }
  fmt::print(
      "input         {} channel(s){}\n", config.input_channels,
      counts.adapter > 0 ? fmt::format(", learned 1x1 conv ({} parameters)", counts.adapter) : "");
  fmt::print("head          {} ({} trainable parameters), descriptor {}-D\n", model.head_kind(),
             counts.head, model.descriptor_dim());
  fmt::print("trainable     {} in all\n", counts.trainable());
}

}  // namespace

void register_model_commands(CLI::App& app) {
  auto* group = app.add_subcommand("model", "inspect the place-recognition model");
  group->require_subcommand(1);
  auto* info_command = group->add_subcommand(
      "info",
      "load model.backbone, check its contract and print parameter counts and the descriptor size");
  auto args = add_config_arguments(*info_command, true);
  info_command->callback([args] { info(*args); });
}

}  // namespace lidarpr::app
