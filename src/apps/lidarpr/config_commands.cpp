#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "apps/lidarpr/commands.h"
#include "config/experiment.h"
#include "config/schema.h"

namespace lidarpr::app {
namespace {

struct KeysOptions {
  std::string format = "text";
};

void show(const ConfigArguments& arguments) {
  const auto loaded = load_config(arguments);
  fmt::print("{}", config::render_experiment(loaded.config));
}

std::string escape_markdown(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '|') out += "\\";
    out += c;
  }
  return out;
}

void keys(const KeysOptions& options) {
  const auto docs = config::experiment_keys();
  if (options.format == "markdown") {
    fmt::print("| key | type | default | description |\n|---|---|---|---|\n");
    for (const auto& doc : docs) {
      if (doc.type == "section") continue;
      fmt::print("| `{}` | {} | `{}` | {} |\n", doc.key, escape_markdown(doc.type),
                 escape_markdown(doc.default_value), escape_markdown(doc.description));
    }
    return;
  }
  std::size_t key_width = 0, type_width = 0;
  for (const auto& doc : docs) {
    key_width = std::max(key_width, doc.key.size());
    type_width = std::max(type_width, doc.type.size());
  }
  for (const auto& doc : docs) {
    if (doc.type == "section") {
      fmt::print("\n{}: {}\n", doc.key, doc.description);
      continue;
    }
    fmt::print("  {:<{}}  {:<{}}  default {}\n  {:<{}}  {}\n", doc.key, key_width, doc.type,
               type_width, doc.default_value.empty() ? "''" : doc.default_value, "", key_width,
               doc.description);
  }
}

}  // namespace

void register_config_commands(CLI::App& app) {
  auto* group =
      app.add_subcommand("config", "Inspect configurations: resolved values and every key");
  group->require_subcommand(1);

  auto* show_command = group->add_subcommand(
      "show", "Print the fully resolved config (bases merged, overrides applied, defaults filled)");
  auto show_arguments = add_config_arguments(*show_command, /*file_required=*/false);
  show_command->callback([show_arguments] { show(*show_arguments); });

  auto keys_options = std::make_shared<KeysOptions>();
  auto* keys_command =
      group->add_subcommand("keys", "List every config key with its type, default and meaning");
  keys_command->add_option("--format", keys_options->format, "text or markdown")
      ->check(CLI::IsMember({"text", "markdown"}));
  keys_command->callback([keys_options] { keys(*keys_options); });
}

}  // namespace lidarpr::app
