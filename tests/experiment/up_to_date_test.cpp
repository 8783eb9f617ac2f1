// The up-to-date rules of `lidarpr run` (experiment/up_to_date.h) on files made here: which
// sequences a stage covers, where banks go, and when an export or an evaluation stands.
#include "experiment/up_to_date.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>

#include "bank/bank.h"
#include "core/atomic_file.h"
#include "core/checksum.h"
#include "support/error_matchers.h"
#include "support/test_support.h"

namespace lidarpr::experiment {
namespace {

namespace fs = std::filesystem;
using lidarpr::testing::message_of;
using lidarpr::testing::TempDir;
using ::testing::HasSubstr;

ExperimentConfig config_in(const TempDir& work) {
  ExperimentConfig config;
  config.experiment = "rules";
  config.output.root = (work / "runs").string();
  config.dataset.sequences = {"00", "01", "02"};
  return config;
}

/// A two-frame bank of `sequence` in the store.
void write_small_bank(const ExperimentConfig& config, const std::string& sequence, float value) {
  bank::DescriptorBank bank;
  bank.descriptors = bank::DescriptorMatrix(2, 3);
  bank.descriptors.values = {value, 0, 0, 0, value, 0};
  bank.poses = {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()};
  bank.timestamps = {0.0, 0.1};
  bank.frame_ids = {0, 1};
  bank.meta.sequence = sequence;
  bank::write_bank(bank_store(config) / sequence, bank);
}

TEST(UpToDate, StagesCoverRunSequencesElseTheDatasets) {
  TempDir work;
  ExperimentConfig config = config_in(work);
  EXPECT_EQ(stage_sequences(config), (std::vector<std::string>{"00", "01", "02"}));
  config.run.sequences = {"02", "00"};
  EXPECT_EQ(stage_sequences(config), (std::vector<std::string>{"02", "00"}));
  config.run.sequences = {"07"};
  EXPECT_THAT(message_of([&] { stage_sequences(config); }),
              HasSubstr("run.sequences: '07' is not one of dataset.sequences [00, 01, 02]"));
  config.run.sequences.clear();
  config.dataset.sequences.clear();
  EXPECT_THAT(message_of([&] { stage_sequences(config); }),
              HasSubstr("dataset.sequences and run.sequences are empty"));
}

TEST(UpToDate, BanksGoToRunBanksElseTheExperimentsFolder) {
  TempDir work;
  ExperimentConfig config = config_in(work);
  EXPECT_EQ(bank_store(config), work / "runs" / "rules" / "banks");
  config.run.banks = (work / "elsewhere").string();
  EXPECT_EQ(bank_store(config), work / "elsewhere");
}

TEST(UpToDate, ABankStandsWhileItsInputsAndFilesAreThoseRecorded) {
  TempDir work;
  ExperimentConfig config = config_in(work);
  config.run.sequences = {"00", "01"};
  const std::string inputs = "model: a\n";
  // The fingerprint is the inputs with the sequence appended, hashed.
  EXPECT_EQ(bank_fingerprint(inputs, "00"), hex64(checksum64("model: a\nsequence: 00\n")));
  EXPECT_NE(bank_fingerprint(inputs, "00"), bank_fingerprint(inputs, "01"));

  ExportStatus status = export_status(config, inputs);
  EXPECT_EQ(status.stale, (std::vector<std::string>{"00", "01"}));
  EXPECT_THAT(status.why, HasSubstr("no bank of 00 in"));
  for (const char* sequence : {"00", "01"}) {
    write_small_bank(config, sequence, 1.0f);
    record_bank(config, sequence, bank_fingerprint(inputs, sequence));
  }
  status = export_status(config, inputs);
  EXPECT_TRUE(status.stale.empty()) << status.why;
  EXPECT_THAT(status.why, HasSubstr("2 banks in"));
  // Other inputs: both stale. A bank rewritten with other rows: that one.
  EXPECT_EQ(export_status(config, "model: b\n").stale, (std::vector<std::string>{"00", "01"}));
  EXPECT_THAT(export_status(config, "model: b\n").why, HasSubstr("made from other inputs"));
  write_small_bank(config, "01", 0.5f);
  status = export_status(config, inputs);
  EXPECT_EQ(status.stale, (std::vector<std::string>{"01"}));
  EXPECT_THAT(status.why, HasSubstr("changed or are missing"));
}

TEST(UpToDate, AnEvaluationStandsWhenItsRecordAndEveryMetricsFileAreThere) {
  TempDir work;
  ExperimentConfig config = config_in(work);
  config.run.sequences = {"00"};
  write_small_bank(config, "00", 1.0f);
  const std::string fingerprint = eval_fingerprint(config);
  EXPECT_FALSE(eval_status(config, fingerprint).up_to_date);
  const fs::path run = work / "runs" / "rules" / "20261221-120000";
  fs::create_directories(run / "00");
  atomic_write_file(run / "config.yaml", "experiment: rules\n");
  atomic_write_file(run / "00" / "metrics.json", "{}\n");
  record_evaluation(run, fingerprint);
  const StageStatus done = eval_status(config, fingerprint);
  EXPECT_TRUE(done.up_to_date);
  EXPECT_THAT(done.why, HasSubstr(run.string()));
  // Other eval settings, or banks that changed, give another fingerprint.
  config.eval.positive_distance += 1.0;
  EXPECT_NE(eval_fingerprint(config), fingerprint);
  EXPECT_FALSE(eval_status(config, eval_fingerprint(config)).up_to_date);
  config.eval.positive_distance -= 1.0;
  write_small_bank(config, "00", 0.5f);
  EXPECT_NE(eval_fingerprint(config), fingerprint);
  // A metrics file gone: the evaluation is incomplete.
  fs::remove(run / "00" / "metrics.json");
  EXPECT_FALSE(eval_status(config, fingerprint).up_to_date);
}

}  // namespace
}  // namespace lidarpr::experiment
