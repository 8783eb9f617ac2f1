#pragma once
/// \file
/// YAML binding of the evaluator's EvalConfig (section `eval`).

#include <set>
#include <string>

#include "config/schema.h"
#include "eval/eval_config.h"

namespace lidarpr::config {

template <>
struct SchemaOf<eval::IntraConfig> {
  static void describe(Fields<eval::IntraConfig>& f) {
    using C = eval::IntraConfig;
    f.add("split", &C::split,
          "per sequence: database = frames before this index, queries = frames from it "
          "(paper's code: 00:3000, 02:3400, 05:1000, 06:1000, 08:1000)")
        .check(
            [](const std::map<std::string, std::int64_t>& split) {
              for (const auto& [name, index] : split) {
                if (index <= 0) return false;
              }
              return true;
            },
            "split indices > 0");
    f.add("split_fraction", &C::split_fraction,
          "database fraction for sequences without a split entry (HeLiPR: 0.75)")
        .check([](double v) { return v > 0.0 && v < 1.0; }, "in (0, 1)");
    f.add("gap_frames", &C::gap_frames,
          "frames skipped between database and queries (paper text 200, its code 0)")
        .min(0);
  }
};

template <>
struct SchemaOf<eval::InterConfig> {
  static void describe(Fields<eval::InterConfig>& f) {
    using C = eval::InterConfig;
    f.add("database_stride", &C::database_stride,
          "keep every n-th database frame (NCLT in the paper: 2)")
        .min(1);
    f.add("query_stride", &C::query_stride, "keep every n-th query frame").min(1);
  }
};

template <>
struct SchemaOf<eval::TimeWindowConfig> {
  static void describe(Fields<eval::TimeWindowConfig>& f) {
    using C = eval::TimeWindowConfig;
    f.add("length_s", &C::length_s,
          "window length w [s]: query t searches [t - w - gap, t - gap]; 0 = all older frames")
        .min(0.0);
    f.add("gap_s", &C::gap_s, "gap before the query [s]; recent frames are not loop closures")
        .min(0.0);
  }
};

template <>
struct SchemaOf<eval::MapConfig> {
  static void describe(Fields<eval::MapConfig>& f) {
    using C = eval::MapConfig;
    f.add("exclude_frames", &C::exclude_frames,
          "frames whose index differs from the query's by at most this are not searched")
        .min(0);
    f.add("exclude_seconds", &C::exclude_seconds,
          "frames whose time differs from the query's by at most this are not searched [s]")
        .min(0.0);
  }
};

template <>
struct SchemaOf<eval::PublishedMetrics> {
  static void describe(Fields<eval::PublishedMetrics>& f) {
    using C = eval::PublishedMetrics;
    f.add("recall_at_1", &C::recall_at_1, "published R@1").range(0.0, 1.0);
    f.add("max_f1", &C::max_f1, "published max-F1").range(0.0, 1.0);
    f.add("auc", &C::auc, "published PR-AUC").range(0.0, 1.0);
    f.add("source", &C::source, "where the published numbers come from");
  }
};

template <>
struct SchemaOf<eval::TableCell> {
  static void describe(Fields<eval::TableCell>& f) {
    using C = eval::TableCell;
    f.add("block", &C::block, "table block of the LaTeX summary, e.g. the dataset (KITTI)");
    f.add("row_group", &C::row_group, "row group within the block, e.g. the head (NetVLAD)");
    f.add("row", &C::row, "row label, e.g. the projection (BEV)");
    f.add("column", &C::column, "column group (R@1, max-F1, AUC), e.g. the sequence (02)");
    f.check(
        "block",
        [](const C& c) {
          return c.empty() ||
                 (!c.block.empty() && !c.row_group.empty() && !c.row.empty() && !c.column.empty());
        },
        "block, row_group, row and column all set, or none");
  }
};

template <>
struct SchemaOf<eval::BatchEntry> {
  static void describe(Fields<eval::BatchEntry>& f) {
    using C = eval::BatchEntry;
    f.add("name", &C::name, "row label and sub-folder name, unique within the batch")
        .required()
        .check(
            [](const std::string& name) {
              return !name.empty() && name.find('/') == std::string::npos && name != "." &&
                     name != "..";
            },
            "a plain non-empty name without '/'");
    f.add("group", &C::group, "entries of one group share an overlaid PR plot (e.g. kitti/02)");
    f.add("bank", &C::bank, "descriptor bank folder of the queries (and database unless inter)")
        .required()
        .non_empty();
    f.add("database_bank", &C::database_bank, "database bank folder (inter regime only)");
    f.add("regime", &C::regime, "intra, inter, time_window or map; empty = eval.regime")
        .one_of({"", "intra", "inter", "time_window", "map"});
    f.add("sequence", &C::sequence, "split lookup name; empty = the bank's meta.json sequence");
    f.add("published", &C::published, "published numbers printed beside ours");
    f.add("table", &C::table,
          "place in the paper-layout LaTeX summary (all entries set: summary.tex uses it)");
    f.check(
        "database_bank",
        [](const C& e) {
          return e.regime == "inter" ? !e.database_bank.empty()
                                     : e.regime.empty() || e.database_bank.empty();
        },
        "a database bank when regime is inter, and none for other regimes");
  }
};

template <>
struct SchemaOf<eval::EvalConfig> {
  static void describe(Fields<eval::EvalConfig>& f) {
    using C = eval::EvalConfig;
    f.add_enum("regime", &C::regime,
               {{"intra", eval::Regime::kIntra},
                {"inter", eval::Regime::kInter},
                {"time_window", eval::Regime::kTimeWindow},
                {"map", eval::Regime::kMap}},
               "database/query choice: intra (split), inter (sessions), time_window, map "
               "(leave-one-out)");
    f.add("positive_distance", &C::positive_distance,
          "tau: a match is correct when the poses are closer than this [m]")
        .greater_than(0.0);
    f.add("planar", &C::planar, "pose distance in x, y only (2-D)");
    f.add("recall_at", &C::recall_at, "k of the reported R@k (R@1% is always reported)")
        .non_empty()
        .min(1);
    f.add("index", &C::index,
          "FAISS index_factory string; Flat = exact IndexFlatL2 (e.g. IVF1024,Flat, HNSW32)")
        .non_empty();
    f.add("normalize", &C::normalize, "L2-normalise descriptors before search");
    f.add("pr_points", &C::pr_points, "thresholds over the observed top-1 distance range")
        .range(2, 1000000);
    f.add("batch_size", &C::batch_size, "frames per describer call").min(1);
    f.add("plots", &C::plots, "write PNG precision-recall curves and trajectory maps");
    f.add("sequence", &C::sequence, "split lookup name; empty = the bank's meta.json sequence");
    f.add("intra", &C::intra, "intra-sequence split");
    f.add("inter", &C::inter, "inter-sequence subsampling");
    f.add("time_window", &C::time_window, "time-window (loop-closure style) regime");
    f.add("map", &C::map, "leave-one-out map regime");
    f.add("batch", &C::batch, "entries of `lidarpr eval-batch`");
    f.check(
        "batch",
        [](const C& c) {
          std::set<std::string> names;
          for (const auto& entry : c.batch) {
            if (!names.insert(entry.name).second) return false;
          }
          return true;
        },
        "entries with unique names");
  }
};

}  // namespace lidarpr::config
