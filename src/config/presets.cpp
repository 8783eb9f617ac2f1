#include "config/presets.h"

#include "core/error.h"

namespace lidarpr::config {
namespace {

// Each preset sets every key that its protocol defines, including those equal to today's
// defaults, so that a preset keeps its meaning when a default changes. Keys a protocol
// does not define (index, normalize, recall_at, ...) are left to the config.
std::vector<EvalPreset> make_presets() {
  return {
      {"paper", "the paper's released code: KITTI intra-sequence split, no gap, 5 m",
       R"(# ../shared/docs/paper-protocol.md, "Parameters used by the released code": database =
# frames before the split, queries = frames from it; the text says 200 frames between
# them, the active code uses 0. Its counting is the `paper` protocol of metrics.json
# (queries without a revisit skipped).
regime: intra
positive_distance: 5.0
negative_distance: 0
planar: false
intra:
  split: {"00": 3000, "02": 3400, "05": 1000, "06": 1000, "08": 1000}
  split_fraction: 0.75   # HeLiPR: database = first 3/4
  gap_frames: 0
)"},
      {"bevplace",
       "BEVPlace / BEVPlace++ retrieval split: 06 split at 600, 200 frames skipped, 5 m",
       R"(# BEVPlace++ (Luo et al., T-RO 2025) KITTI evaluation as ../shared/docs/paper-protocol.md
# records it: the paper's split but 06:600, and 200 frames skipped between database and
# queries. Peers' R@1 on this split (BEVPlace 99.7 / 98.1 / 99.3 / 100 on 00 / 02 / 05 / 06)
# count as R@1 here.
regime: intra
positive_distance: 5.0
negative_distance: 0
planar: false
intra:
  split: {"00": 3000, "02": 3400, "05": 1000, "06": 600, "08": 1000}
  gap_frames: 200
)"},
      {"scancontext",
       "Scan Context (IROS 2018): past frames but the 50 most recent, true revisit within 4 m",
       R"(# Kim and Kim, "Scan Context", IROS 2018, Sec. IV, and its original implementation
# (Scancontext.cpp, NUM_EXCLUDE_RECENT = 50): the 50 most recent descriptors, the query's
# own among them, are not searched, so query q searches frames 0 .. q-50 and the 49
# frames before it are excluded (gap_frames 49). A loop is true within 4 m; its later
# evaluator counts 5 m: set positive_distance: 5 beside the preset. The top-1 comes from
# 10 ring-key candidates re-ranked by the Scan Context distance: scan_context.candidates
# (default 10) with describer: scan_context.
regime: time_window
positive_distance: 4.0
negative_distance: 0
planar: false
time_window:
  length_s: 0
  gap_s: 0
  gap_frames: 49
  first_query: 0
)"},
      {"logg3d",
       "LoGG3D-Net (ICRA 2022) on KITTI: past beyond 30 s, true within 3 m, false beyond 20 m",
       R"(# LoGG3D-Net (Vidanapathirana et al., ICRA 2022), evaluation/eval_sequence.py with
# config/eval_config.py: a query searches frames older than 30 s (skip_time) and skips
# while there are none; an accepted top-1 within 3 m (revisit_criteria) is a TP, one
# beyond 20 m (not_revisit_criteria) a FP, one in between counts as neither; a rejected
# query is a FN when a frame within 3 m exists in its database, else a TN: the
# loop_closure protocol of metrics.json with the neutral zone. MulRan: preset logg3d_mulran.
regime: time_window
positive_distance: 3.0
negative_distance: 20.0
planar: false
time_window:
  length_s: 0
  gap_s: 30
  gap_frames: 0
  first_query: 0
)"},
      {"logg3d_mulran", "LoGG3D-Net on MulRan: as logg3d with 90 s excluded",
       R"(# LoGG3D-Net's MulRan evaluation: as the logg3d preset (3 m / 20 m with a neutral zone)
# but skip_time 90 s.
regime: time_window
positive_distance: 3.0
negative_distance: 20.0
planar: false
time_window:
  length_s: 0
  gap_s: 90
  gap_frames: 0
  first_query: 0
)"},
      {"overlaptransformer",
       "OverlapTransformer (RA-L 2022) on KITTI 00: 100 frames excluded, queries from 150",
       R"(# OverlapTransformer (Ma et al., RA-L 2022), KITTI 00 evaluation: a query searches every
# earlier frame but the 100 most recent, and queries start at frame 150. Its ground truth
# is scan overlap > 0.3 (OverlapNet's range-image overlap), which needs the scans; banks
# hold poses only, so lidarpr stands in a pose distance of 4 m, the radius within which
# overlap > 0.3 holds for most KITTI revisits (docs/evaluation.md, "Presets").
regime: time_window
positive_distance: 4.0
negative_distance: 0
planar: false
time_window:
  length_s: 0
  gap_s: 0
  gap_frames: 100
  first_query: 150
)"},
  };
}

}  // namespace

const std::vector<EvalPreset>& eval_presets() {
  static const std::vector<EvalPreset> presets = make_presets();
  return presets;
}

const EvalPreset* find_eval_preset(const std::string& name) {
  for (const auto& preset : eval_presets()) {
    if (preset.name == name) return &preset;
  }
  return nullptr;
}

std::vector<std::string> eval_preset_names() {
  std::vector<std::string> names;
  for (const auto& preset : eval_presets()) names.push_back(preset.name);
  return names;
}

void expand_eval_preset(Value& tree) {
  Value* eval = tree.find("eval");
  if (eval == nullptr || !eval->is_map()) return;
  const Value* name = eval->find("preset");
  if (name == nullptr || !name->is_scalar() || name->text().empty()) return;
  const EvalPreset* preset = find_eval_preset(name->text());
  if (preset == nullptr) return;
  Value expanded = parse_yaml(preset->yaml, "eval.preset " + preset->name);
  LIDARPR_CHECK(expanded.is_map(), "eval preset '{}' is not a YAML map", preset->name);
  expanded.merge(*eval);
  *eval = std::move(expanded);
}

}  // namespace lidarpr::config
