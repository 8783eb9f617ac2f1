#include "config/schema.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "config/loader.h"
#include "core/error.h"
#include "support/error_matchers.h"

namespace lidarpr::config {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

enum class Head { kNetVlad, kMeanStd };

struct OptimizerConfig {
  double lr = 1e-5;            // [1]
  double weight_decay = 0.04;  // [1]
};

struct EntryConfig {
  std::string checkpoint;  // required
  std::vector<std::string> sequences = {"02"};
};

struct TrainConfig {
  int epochs = 50;
  double pos_threshold = 5.0;   // [m]
  double neg_threshold = 10.0;  // [m]
  bool augment = true;
  std::string name = "run";
  Head head = Head::kNetVlad;
  std::vector<double> milestones = {10.0, 20.0};
  std::map<std::string, int> splits = {{"00", 3000}};
  std::optional<double> clip;
  OptimizerConfig optimizer;
  std::vector<EntryConfig> entries;
  std::vector<Head> heads = {Head::kNetVlad};
};

}  // namespace

template <>
struct SchemaOf<OptimizerConfig> {
  static void describe(Fields<OptimizerConfig>& f) {
    f.add("lr", &OptimizerConfig::lr, "learning rate").greater_than(0.0);
    f.add("weight_decay", &OptimizerConfig::weight_decay, "AdamW weight decay").min(0.0);
  }
};

template <>
struct SchemaOf<EntryConfig> {
  static void describe(Fields<EntryConfig>& f) {
    f.add("checkpoint", &EntryConfig::checkpoint, "model checkpoint").required();
    f.add("sequences", &EntryConfig::sequences, "sequences to evaluate").non_empty();
  }
};

template <>
struct SchemaOf<TrainConfig> {
  static void describe(Fields<TrainConfig>& f) {
    f.add("epochs", &TrainConfig::epochs, "epochs").range(1, 1000);
    f.add("pos_threshold", &TrainConfig::pos_threshold, "positive radius [m]").greater_than(0.0);
    f.add("neg_threshold", &TrainConfig::neg_threshold, "negative radius [m]").greater_than(0.0);
    f.add("augment", &TrainConfig::augment, "rotate anchors");
    f.add("name", &TrainConfig::name, "a name").non_empty();
    f.add_enum("head", &TrainConfig::head,
               {{"netvlad", Head::kNetVlad}, {"mean_std", Head::kMeanStd}}, "aggregation head");
    f.add("milestones", &TrainConfig::milestones, "lr steps").min(0.0);
    f.add("splits", &TrainConfig::splits, "database/query split per sequence");
    f.add("clip", &TrainConfig::clip, "gradient clipping norm").greater_than(0.0);
    f.add("optimizer", &TrainConfig::optimizer, "optimiser");
    f.add("entries", &TrainConfig::entries, "evaluation entries");
    f.add_enum_list("heads", &TrainConfig::heads,
                    {{"netvlad", Head::kNetVlad}, {"mean_std", Head::kMeanStd}}, "heads to compare")
        .non_empty();
    f.check(
        "neg_threshold", [](const TrainConfig& c) { return c.neg_threshold > c.pos_threshold; },
        "greater than pos_threshold");
  }
};

namespace {

TrainConfig bind_text(const std::string& yaml, std::vector<std::string> overrides = {}) {
  Value root = parse_yaml(yaml, "train.yaml");
  apply_overrides(root, overrides);
  return bind_config<TrainConfig>(root, "train.yaml");
}

std::string error_of(const std::string& yaml, std::vector<std::string> overrides = {}) {
  return lidarpr::testing::message_of([&] { bind_text(yaml, std::move(overrides)); });
}

TEST(Schema, AbsentKeysKeepTheStructDefaults) {
  const TrainConfig config = bind_text("{}");
  EXPECT_EQ(config.epochs, 50);
  EXPECT_DOUBLE_EQ(config.optimizer.lr, 1e-5);
  EXPECT_EQ(config.head, Head::kNetVlad);
  EXPECT_FALSE(config.clip.has_value());
  EXPECT_THAT(config.milestones, ElementsAre(10.0, 20.0));
}

TEST(Schema, ParsesEveryKindOfValue) {
  const TrainConfig config = bind_text(
      "epochs: 3\naugment: false\nname: '00'\nhead: mean_std\nmilestones: [1.5, 2]\n"
      "splits: {02: 3400, 05: 1000}\nclip: 1.0\noptimizer: {lr: 2e-4}\n"
      "entries:\n  - {checkpoint: a.pt}\n  - {checkpoint: b.pt, sequences: [05, 06]}\n");
  EXPECT_EQ(config.epochs, 3);
  EXPECT_FALSE(config.augment);
  EXPECT_EQ(config.name, "00");
  EXPECT_EQ(config.head, Head::kMeanStd);
  EXPECT_THAT(config.milestones, ElementsAre(1.5, 2.0));
  EXPECT_EQ(config.splits.at("02"), 3400);
  EXPECT_EQ(config.splits.count("00"), 0u);  // a given map replaces the default map
  EXPECT_DOUBLE_EQ(*config.clip, 1.0);
  EXPECT_DOUBLE_EQ(config.optimizer.lr, 2e-4);
  EXPECT_DOUBLE_EQ(config.optimizer.weight_decay, 0.04);
  ASSERT_EQ(config.entries.size(), 2u);
  EXPECT_THAT(config.entries[0].sequences, ElementsAre("02"));
  EXPECT_THAT(config.entries[1].sequences, ElementsAre("05", "06"));
}

TEST(Schema, OverridesReachNestedKeysAndLists) {
  const TrainConfig config =
      bind_text("optimizer: {lr: 0.1}\n", {"optimizer.lr=0.5", "milestones=[4]", "head=mean_std"});
  EXPECT_DOUBLE_EQ(config.optimizer.lr, 0.5);
  EXPECT_THAT(config.milestones, ElementsAre(4.0));
  EXPECT_EQ(config.head, Head::kMeanStd);
}

TEST(Schema, UnknownKeySuggestsTheNearestValidKey) {
  EXPECT_EQ(error_of("optimizer:\n  lrr: 0.1\n"),
            "train.yaml:2:3: optimizer.lrr: unknown key; did you mean 'optimizer.lr'?");
  EXPECT_THAT(error_of("optimiser: {}\n"), HasSubstr("did you mean 'optimizer'?"));
  EXPECT_THAT(error_of("zzzzzz: 1\n"), HasSubstr("unknown key; valid keys here: epochs, "));
  EXPECT_THAT(
      error_of("{}", {"optimizer.l_r=1"}),
      HasSubstr("--set optimizer.l_r=1: optimizer.l_r: unknown key; did you mean 'optimizer.lr'?"));
}

TEST(Schema, WrongTypesNameKeyValueAndExpectation) {
  EXPECT_EQ(error_of("optimizer:\n  lr: fast\n"),
            "train.yaml:2:7: optimizer.lr: got a scalar 'fast', expected a finite number");
  EXPECT_THAT(error_of("epochs: 2.5\n"),
              HasSubstr("epochs: got a scalar '2.5', expected an integer"));
  EXPECT_THAT(error_of("augment: maybe\n"),
              HasSubstr("augment: got a scalar 'maybe', expected a bool"));
  EXPECT_THAT(error_of("milestones: 3\n"),
              HasSubstr("milestones: got a scalar '3', expected a list of float"));
  EXPECT_THAT(error_of("milestones: [1, x]\n"),
              HasSubstr("milestones[1]: got a scalar 'x', expected a finite number"));
  // Infinity and NaN, written out or overflowing, have no meaning for any key.
  for (const char* text : {"1e400", "-1e400", ".inf", "-.inf", ".nan", "inf", "nan"}) {
    EXPECT_THAT(
        error_of(fmt::format("optimizer:\n  lr: {}\n", text)),
        HasSubstr(fmt::format("optimizer.lr: got a scalar '{}', expected a finite number", text)))
        << text;
  }
  EXPECT_THAT(error_of("optimizer: 3\n"),
              HasSubstr("optimizer: got a scalar '3', expected a mapping"));
  EXPECT_THAT(error_of("name: [a]\n"), HasSubstr("name: got a list '[a]', expected a string"));
  EXPECT_THAT(error_of("splits: {00: many}\n"),
              HasSubstr("splits.00: got a scalar 'many', expected an integer"));
  EXPECT_THAT(
      error_of("head: netvald\n"),
      HasSubstr(
          "head: got 'netvald', expected one of netvlad, mean_std (did you mean 'netvlad'?)"));
}

TEST(Schema, RangesAndRulesAreChecked) {
  EXPECT_EQ(error_of("epochs: 0\n"), "train.yaml:1:9: epochs: got '0', expected in [1, 1000]");
  EXPECT_THAT(error_of("optimizer: {lr: -1}\n"), HasSubstr("optimizer.lr: got '-1', expected > 0"));
  EXPECT_THAT(error_of("milestones: [1, -2]\n"), HasSubstr("expected each >= 0"));
  EXPECT_THAT(error_of("clip: 0\n"), HasSubstr("clip: got '0', expected > 0"));
  EXPECT_THAT(error_of("name: ''\n"), HasSubstr("name: got '', expected non-empty"));
  EXPECT_EQ(error_of("pos_threshold: 12\nneg_threshold: 10\n"),
            "train.yaml:2:16: neg_threshold: got '10', expected greater than pos_threshold");
}

TEST(Schema, EnumListsNameEachBadItemWithASuggestion) {
  EXPECT_THAT(bind_text("heads: [mean_std, netvlad]\n").heads,
              ElementsAre(Head::kMeanStd, Head::kNetVlad));
  EXPECT_THAT(bind_text("{}", {"heads=[mean_std]"}).heads, ElementsAre(Head::kMeanStd));
  EXPECT_EQ(error_of("heads: [netvlad, mean_sdt]\n"),
            "train.yaml:1:18: heads[1]: got 'mean_sdt', expected one of netvlad, mean_std (did you "
            "mean 'mean_std'?)");
  EXPECT_THAT(error_of("heads: netvlad\n"),
              HasSubstr("heads: got a scalar 'netvlad', expected a list of names, each one of "
                        "netvlad, mean_std"));
  EXPECT_THAT(error_of("heads: []\n"), HasSubstr("heads: got '[]', expected non-empty"));
  const std::string yaml = to_yaml(encode_config(bind_text("heads: [mean_std]\n")));
  EXPECT_THAT(yaml, HasSubstr("heads: [mean_std]"));
  EXPECT_THAT(bind_config<TrainConfig>(parse_yaml(yaml, "again.yaml"), "again.yaml").heads,
              ElementsAre(Head::kMeanStd));
  for (const auto& doc : document_config<TrainConfig>()) {
    if (doc.key != "heads") continue;
    EXPECT_EQ(doc.type, "list of one of netvlad, mean_std, non-empty");
    EXPECT_EQ(doc.default_value, "[netvlad]");
  }
}

TEST(Schema, MissingRequiredValueIsReported) {
  EXPECT_EQ(error_of("entries:\n  - {sequences: [02]}\n"),
            "train.yaml: entries[0].checkpoint: missing required value (string)");
}

TEST(Schema, AllProblemsAreReportedAtOnce) {
  const std::string message = error_of("epochs: 0\noptimizer: {lr: x}\nbogus: 1\n");
  EXPECT_THAT(message, HasSubstr("3 problems in the configuration:"));
  EXPECT_THAT(message, HasSubstr("epochs"));
  EXPECT_THAT(message, HasSubstr("optimizer.lr"));
  EXPECT_THAT(message, HasSubstr("bogus"));
}

TEST(Schema, EncodeThenBindIsTheIdentity) {
  const TrainConfig original = bind_text(
      "epochs: 7\nname: '00'\nhead: mean_std\nclip: 0.5\nsplits: {02: 1}\n"
      "entries: [{checkpoint: c.pt}]\n");
  const std::string yaml = to_yaml(encode_config(original));
  const TrainConfig again = bind_config<TrainConfig>(parse_yaml(yaml, "again.yaml"), "again.yaml");
  EXPECT_EQ(again.epochs, 7);
  EXPECT_EQ(again.name, "00");
  EXPECT_EQ(again.head, Head::kMeanStd);
  EXPECT_DOUBLE_EQ(*again.clip, 0.5);
  EXPECT_EQ(again.splits, original.splits);
  EXPECT_EQ(again.entries[0].checkpoint, "c.pt");
  EXPECT_EQ(to_yaml(encode_config(again)), yaml);
  EXPECT_THAT(yaml, HasSubstr("name: \"00\""));  // quoted, so it is not read back as a number
}

TEST(Schema, DocumentsEveryKeyWithTypeDefaultAndConstraint) {
  const auto docs = document_config<TrainConfig>();
  auto find = [&](const std::string& key) {
    for (const auto& doc : docs) {
      if (doc.key == key) return doc;
    }
    return KeyDoc{};
  };
  EXPECT_EQ(find("epochs").type, "int, in [1, 1000]");
  EXPECT_EQ(find("epochs").default_value, "50");
  EXPECT_EQ(find("optimizer.lr").default_value, "1e-05");
  EXPECT_EQ(find("optimizer").type, "section");
  EXPECT_EQ(find("head").type, "one of netvlad, mean_std");
  EXPECT_EQ(find("clip").default_value, "null");
  EXPECT_EQ(find("splits").default_value, "{00: 3000}");
  EXPECT_EQ(find("neg_threshold").description, "negative radius [m]");
}

TEST(Suggest, EditDistanceAndNearestName) {
  EXPECT_EQ(edit_distance("optimizer", "optimiser"), 1u);
  EXPECT_EQ(edit_distance("lr", "rl"), 1u);  // a transposition is one edit
  EXPECT_EQ(edit_distance("", "abc"), 3u);
  EXPECT_EQ(nearest_name("epoch", {"epochs", "seed"}), std::optional<std::string>("epochs"));
  EXPECT_EQ(nearest_name("completely_different", {"epochs", "seed"}), std::nullopt);
}

}  // namespace
}  // namespace lidarpr::config
