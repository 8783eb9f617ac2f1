#include "config/experiment.h"

#include <algorithm>
#include <map>
#include <memory>

#include "config/batch_grid.h"
#include "config/loader.h"
#include "config/presets.h"
#include "config/schema.h"
// One header per module section; each declares SchemaOf<> for that module's structs.
#include "config/schemas/data_schema.h"
#include "config/schemas/ensemble_schema.h"
#include "config/schemas/eval_schema.h"
#include "config/schemas/loop_schema.h"
#include "config/schemas/model_schema.h"
#include "config/schemas/output_schema.h"
#include "config/schemas/pose_graph_schema.h"
#include "config/schemas/pretrain_schema.h"
#include "config/schemas/projection_schema.h"
#include "config/schemas/rerank_schema.h"
#include "config/schemas/run_schema.h"
#include "config/schemas/scan_context_schema.h"
#include "config/schemas/sim_schema.h"
#include "config/schemas/train_schema.h"
#include "core/error.h"
#include "describe/describe_settings.h"
#include "projection/types.h"

namespace lidarpr::config {

template <>
struct SchemaOf<ExperimentConfig> {
  static void describe(Fields<ExperimentConfig>& f) {
    f.add("experiment", &ExperimentConfig::experiment,
          "experiment name; runs go to <output.root>/<experiment>/<YYYYmmdd-HHMMSS>/")
        .non_empty()
        .check(is_plain_name, "a plain name without '/'");
    f.add("seed", &ExperimentConfig::seed,
          "seed of every random draw (simulation, sampling, init)");
    f.add("output", &ExperimentConfig::output, "where runs are written and how progress is shown");
    f.add("dataset", &ExperimentConfig::dataset,
          "scan source: format, root, sequences, sensor model, frame selection, ground truth");
    f.add("simulation", &ExperimentConfig::simulation,
          "synthetic multi-session LiDAR datasets (world, trajectory, sensor, sessions, format)");
    f.add("preprocess", &ExperimentConfig::preprocess,
          "scan preprocessing: range limits, ground removal, ROI box, voxels, curvature");
    f.add("projection", &ExperimentConfig::projection,
          "the four 2-D projections: bev, polar, range, front");
    f.add("cache", &ExperimentConfig::cache,
          "projection-tensor cache: folder, dtype, build threads");
    f.add_enum("describer", &ExperimentConfig::describer, describer_kind_names().pairs(),
               "what describes the frames in export, eval, run and loop: the place model "
               "(sections model, projection), the Scan Context baseline (section "
               "scan_context) or an ensemble of describers (section ensemble: export and "
               "loop)");
    f.add("ensemble", &ExperimentConfig::ensemble,
          "the members of describer: ensemble, each this config with a few keys set, and "
          "their fusion");
    f.add("model", &ExperimentConfig::model, "DINOv3 backbone, LoRA adapters and descriptor head");
    f.add("scan_context", &ExperimentConfig::scan_context,
          "Scan Context baseline (describer: scan_context), the original's defaults");
    f.add("rerank", &ExperimentConfig::rerank,
          "the place model's candidates re-ranked by the column-aligned distance of their range "
          "or polar images (evaluation of banks that carry the signatures)");
    f.add("train", &ExperimentConfig::train,
          "trainer: tuples, mining, AdamW groups, schedule, validation");
    f.add("pretrain", &ExperimentConfig::pretrain,
          "`lidarpr pretrain`: every backbone weight trained on other worlds, for a stand-in "
          "of pretrained weights");
    f.add("eval", &ExperimentConfig::eval, "evaluation: regimes, metrics, batch evaluation");
    f.add("run", &ExperimentConfig::run,
          "the pipeline of `lidarpr run`: stages, sequences, bank store");
    f.add("loop", &ExperimentConfig::loop,
          "online loop closure (`lidarpr loop`, the recognition library): policy, "
          "verification, map index, replay odometry, threshold calibration");
    f.add("pose_graph", &ExperimentConfig::pose_graph,
          "the pose graph of `lidarpr loop --optimize`: solver, robust loss, edge noise");
  }
};

namespace {

/// Gives every batch entry that names a preset its own eval section: the preset's keys
/// under the eval keys as written (before eval.preset was expanded), so that written keys
/// win as they do for eval.preset. Entries sharing a preset share one section.
void resolve_entry_presets(ExperimentConfig& config, const std::optional<Value>& written_eval,
                           const std::string& origin) {
  std::map<std::string, std::shared_ptr<const eval::EvalConfig>> sections;
  for (eval::BatchEntry& entry : config.eval.batch) {
    if (entry.preset.empty()) continue;
    auto& section = sections[entry.preset];
    if (!section) {
      const Source source{"eval.batch entry '" + entry.name + "' preset", 0, 0};
      Value eval = written_eval ? *written_eval : Value::map(source);
      eval.erase("batch");
      eval.erase("batch_grid");
      eval.set("preset", Value::scalar(entry.preset, source));
      Value root = Value::map(source);
      root.set("eval", std::move(eval));
      expand_eval_preset(root);
      section = std::make_shared<const eval::EvalConfig>(
          bind_config<ExperimentConfig>(root, origin).eval);
    }
    entry.preset_config = section;
  }
}

/// Settings one section implies for another: the model describes images of the size of
/// the projection it trains on (a MixVPR head is sized by it).
void derive_settings(ExperimentConfig& config) {
  const auto kind = projection::projection_kind_names().find(config.train.data.projection);
  if (!kind) return;  // refused, naming the key, where the projection is used
  const auto& p = config.projection;
  const auto size = [&]() -> std::pair<int, int> {
    switch (*kind) {
      case projection::ProjectionKind::kBev:
        return {p.bev.height, p.bev.width};
      case projection::ProjectionKind::kPolar:
        return {p.polar.height, p.polar.width};
      case projection::ProjectionKind::kRange:
        return {p.range.height, p.range.width};
      case projection::ProjectionKind::kFront:
        return {p.front.height, p.front.width};
    }
    return {0, 0};
  }();
  config.model.image_height = size.first;
  config.model.image_width = size.second;
}

LoadedExperiment load(const std::optional<std::filesystem::path>& file,
                      const std::vector<std::string>& overrides, bool resolve_members);

/// With `describer: ensemble`, each member's config: `file` with the command's `overrides`,
/// then the member's own `set` (describer model unless it says otherwise).
void resolve_ensemble(ExperimentConfig& config, const std::optional<std::filesystem::path>& file,
                      const std::vector<std::string>& overrides, const std::string& origin) {
  if (config.describer != DescriberKind::kEnsemble) return;
  if (config.ensemble.members.empty()) {
    fail(
        "{}: describer: ensemble needs ensemble.members (each a name, a weight, a checkpoint and "
        "the keys it sets)",
        origin);
  }
  for (const auto& member : config.ensemble.members) {
    std::vector<std::string> member_overrides = overrides;
    member_overrides.push_back("describer=model");
    member_overrides.insert(member_overrides.end(), member.set.begin(), member.set.end());
    auto member_config = with_context(fmt::format("{}: ensemble member '{}'", origin, member.name),
                                      [&] { return load(file, member_overrides, false).config; });
    if (member_config.describer == DescriberKind::kEnsemble) {
      fail("{}: ensemble member '{}' sets describer=ensemble: a member is a model or Scan Context",
           origin, member.name);
    }
    config.ensemble_members.push_back(
        std::make_shared<const ExperimentConfig>(std::move(member_config)));
  }
}

}  // namespace

namespace {

/// load_experiment(); an ensemble's members (loaded through it) resolve no members of their
/// own, so a member that names the ensemble again is refused instead of recursing.
LoadedExperiment load(const std::optional<std::filesystem::path>& file,
                      const std::vector<std::string>& overrides, bool resolve_members) {
  LoadedExperiment loaded;
  loaded.origin = file ? file->string() : "defaults";
  loaded.tree = file ? load_config_file(*file) : Value::map(Source{"defaults", 0, 0});
  apply_overrides(loaded.tree, overrides);
  std::optional<Value> written_eval;
  if (const Value* eval = loaded.tree.find("eval"); eval != nullptr && eval->is_map()) {
    written_eval = *eval;
  }
  expand_eval_preset(loaded.tree);
  loaded.config = bind_config<ExperimentConfig>(loaded.tree, loaded.origin);
  derive_settings(loaded.config);
  if (resolve_members) resolve_ensemble(loaded.config, file, overrides, loaded.origin);
  with_context(loaded.origin, [&] { expand_batch_grids(loaded.config.eval); });
  resolve_entry_presets(loaded.config, written_eval, loaded.origin);
  return loaded;
}

}  // namespace

LoadedExperiment load_experiment(const std::optional<std::filesystem::path>& file,
                                 const std::vector<std::string>& overrides) {
  return load(file, overrides, true);
}

std::string render_experiment(const ExperimentConfig& config) {
  return to_yaml(encode_config(config));
}

describe::DescribeSettings describe_settings(const ExperimentConfig& config) {
  describe::DescribeSettings settings;
  settings.seed = config.seed;
  settings.dataset = config.dataset;
  settings.preprocess = config.preprocess;
  settings.projection = config.projection;
  settings.cache = config.cache;
  settings.describer = config.describer;
  settings.model = config.model;
  settings.scan_context = config.scan_context;
  settings.rerank = config.rerank;
  settings.model_projection = config.train.data.projection;
  settings.head_init_frames = config.train.head_init_frames;
  settings.model_keys = render_keys(config, {"seed", "model.input_channels", "model.lora",
                                             "model.head", "train.head_init_frames"});
  settings.output = config.output;
  settings.eval = config.eval;
  return settings;
}

std::string render_keys(const ExperimentConfig& config, const std::vector<std::string>& keys) {
  const Value root = encode_config(config);
  std::string text;
  for (const auto& key : keys) {
    const Value* value = &root;
    std::size_t start = 0;
    while (value != nullptr && start <= key.size()) {
      const std::size_t dot = std::min(key.find('.', start), key.size());
      value = value->find(key.substr(start, dot - start));
      start = dot + 1;
    }
    LIDARPR_CHECK(value != nullptr, "render_keys: '{}' is not a config key", key);
    Value single = Value::map({});
    single.set(key, *value);
    text += to_yaml(single);
  }
  return text;
}

std::vector<KeyDoc> experiment_keys() {
  return document_config<ExperimentConfig>();
}

}  // namespace lidarpr::config
