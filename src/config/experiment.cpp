#include "config/experiment.h"

#include <algorithm>

#include "config/loader.h"
#include "config/schema.h"
// One header per module section; each declares SchemaOf<> for that module's structs.
#include "config/schemas/data_schema.h"
#include "config/schemas/eval_schema.h"
#include "config/schemas/loop_schema.h"
#include "config/schemas/model_schema.h"
#include "config/schemas/output_schema.h"
#include "config/schemas/projection_schema.h"
#include "config/schemas/run_schema.h"
#include "config/schemas/scan_context_schema.h"
#include "config/schemas/sim_schema.h"
#include "config/schemas/train_schema.h"
#include "core/error.h"

namespace lidarpr::config {

template <>
struct SchemaOf<ExperimentConfig> {
  static void describe(Fields<ExperimentConfig>& f) {
    f.add("experiment", &ExperimentConfig::experiment,
          "experiment name; runs go to <output.root>/<experiment>/<YYYYmmdd-HHMMSS>/")
        .non_empty()
        .check(
            [](const std::string& name) {
              return name.find('/') == std::string::npos && name != "." && name != "..";
            },
            "a plain name without '/'");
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
    f.add_enum("describer", &ExperimentConfig::describer,
               {{describer_kind_name(DescriberKind::kModel), DescriberKind::kModel},
                {describer_kind_name(DescriberKind::kScanContext), DescriberKind::kScanContext}},
               "what describes the frames in export, eval and run: the place model (sections "
               "model, projection) or the Scan Context baseline (section scan_context)");
    f.add("model", &ExperimentConfig::model, "DINOv3 backbone, LoRA adapters and descriptor head");
    f.add("scan_context", &ExperimentConfig::scan_context,
          "Scan Context baseline (describer: scan_context), the original's defaults");
    f.add("train", &ExperimentConfig::train,
          "trainer: tuples, mining, AdamW groups, schedule, validation");
    f.add("eval", &ExperimentConfig::eval, "evaluation: regimes, metrics, batch evaluation");
    f.add("run", &ExperimentConfig::run,
          "the pipeline of `lidarpr run`: stages, sequences, bank store");
    f.add("loop", &ExperimentConfig::loop,
          "online loop closure (`lidarpr loop`, the recognition library): policy, "
          "verification, map index, replay odometry, threshold calibration");
  }
};

LoadedExperiment load_experiment(const std::optional<std::filesystem::path>& file,
                                 const std::vector<std::string>& overrides) {
  LoadedExperiment loaded;
  loaded.origin = file ? file->string() : "defaults";
  loaded.tree = file ? load_config_file(*file) : Value::map(Source{"defaults", 0, 0});
  apply_overrides(loaded.tree, overrides);
  loaded.config = bind_config<ExperimentConfig>(loaded.tree, loaded.origin);
  return loaded;
}

std::string render_experiment(const ExperimentConfig& config) {
  return to_yaml(encode_config(config));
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
