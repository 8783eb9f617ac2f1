#include "train/training_log.h"

#include <algorithm>

#include "core/atomic_file.h"
#include "train/curves.h"
#include "train/tensorboard.h"

namespace lidarpr::train {
namespace fs = std::filesystem;
namespace {

const std::vector<std::string> kStepColumns = {
    "step",      "epoch",   "step_in_epoch", "loss",         "tuples",
    "violating", "lr_lora", "lr_head",       "tuples_per_s", "seconds"};
const std::vector<std::string> kEpochColumns = {"epoch",
                                                "step",
                                                "loss",
                                                "violating_share",
                                                "mined_violating_share",
                                                "recall_at_1",
                                                "data_wait_share",
                                                "tuples_per_s",
                                                "seconds"};

ScalarTable read_table(const fs::path& path, const std::vector<std::string>& columns) {
  if (!fs::exists(path)) return ScalarTable(columns);
  return ScalarTable::from_csv(read_file(path), columns, path.string());
}

std::size_t column_index(const std::vector<std::string>& columns, const std::string& name) {
  return static_cast<std::size_t>(std::find(columns.begin(), columns.end(), name) -
                                  columns.begin());
}

}  // namespace

TrainingLog::TrainingLog(fs::path run_dir, bool writer)
    : run_dir_(std::move(run_dir)), writer_(writer), steps_(kStepColumns), epochs_(kEpochColumns) {}

TrainingLog::~TrainingLog() = default;
TrainingLog::TrainingLog(TrainingLog&&) noexcept = default;
TrainingLog& TrainingLog::operator=(TrainingLog&&) noexcept = default;

void TrainingLog::resume(std::int64_t global_step, int epochs_done) {
  steps_ = read_table(run_dir_ / "steps.csv", kStepColumns);
  steps_.drop_rows_after("step", static_cast<double>(global_step));
  epochs_ = read_table(run_dir_ / "epochs.csv", kEpochColumns);
  epochs_.drop_rows_after("epoch", static_cast<double>(epochs_done - 1));
}

void TrainingLog::open_events() {
  if (writer_) events_ = std::make_unique<EventWriter>(run_dir_ / "tensorboard");
}

void TrainingLog::scalar(const char* tag, std::int64_t step, double value) {
  if (events_) events_->add_scalar(tag, step, value);
}

void TrainingLog::add_step(const StepRecord& step, double lr_lora, double lr_head) {
  const double tuples = static_cast<double>(step.tuples);
  steps_.add_row({static_cast<double>(step.global_step), static_cast<double>(step.epoch),
                  static_cast<double>(step.step_in_epoch), step.loss, tuples,
                  static_cast<double>(step.violating), lr_lora, lr_head,
                  tuples / std::max(1e-9, step.seconds), step.seconds});
  scalar("train/loss", step.global_step, step.loss);
  scalar("train/violating_share", step.global_step, static_cast<double>(step.violating) / tuples);
  scalar("train/lr_factor", step.global_step, step.lr_factor);
}

void TrainingLog::add_epoch(const EpochRecord& epoch, std::int64_t global_step,
                            std::optional<double> all_reduce_share) {
  epochs_.add_row({static_cast<double>(epoch.epoch), static_cast<double>(global_step), epoch.loss,
                   epoch.violating_share, epoch.mined_violating_share, epoch.recall_at_1,
                   epoch.data_wait_share, epoch.tuples_per_second, epoch.seconds});
  scalar("epoch/loss", global_step, epoch.loss);
  scalar("epoch/violating_share", global_step, epoch.violating_share);
  if (epoch.mined_violating_share >= 0)
    scalar("epoch/mined_violating_share", global_step, epoch.mined_violating_share);
  if (epoch.recall_at_1 >= 0) scalar("val/recall_at_1", global_step, epoch.recall_at_1);
  scalar("epoch/data_wait_share", global_step, epoch.data_wait_share);
  scalar("epoch/tuples_per_s", global_step, epoch.tuples_per_second);
  if (all_reduce_share) scalar("epoch/all_reduce_share", global_step, *all_reduce_share);
}

EpochTotals TrainingLog::totals(int epoch) const {
  const auto& columns = steps_.columns();
  const std::size_t epoch_at = column_index(columns, "epoch");
  const std::size_t loss_at = column_index(columns, "loss");
  const std::size_t tuples_at = column_index(columns, "tuples");
  const std::size_t violating_at = column_index(columns, "violating");
  EpochTotals totals;
  for (const auto& row : steps_.rows()) {
    if (static_cast<int>(row[epoch_at]) != epoch) continue;
    totals.loss_sum += row[loss_at] * row[tuples_at];
    totals.tuples += row[tuples_at];
    totals.violating += row[violating_at];
  }
  return totals;
}

void TrainingLog::write() const {
  if (!writer_) return;
  atomic_write_file(run_dir_ / "steps.csv", steps_.to_csv());
  atomic_write_file(run_dir_ / "epochs.csv", epochs_.to_csv());
  if (steps_.empty()) return;
  const auto steps = steps_.column("step");
  const auto losses = steps_.column("loss");
  std::vector<double> epoch_x;
  for (double e : epochs_.column("epoch")) epoch_x.push_back(e + 1);
  write_curves_png(
      run_dir_ / "curves.png",
      {{"loss per step",
        {{"loss", steps, losses}, {"moving average", steps, moving_average(losses, 20)}},
        "step",
        "triplet loss"},
       {"loss per epoch", {{"loss", epoch_x, epochs_.column("loss")}}, "epoch", "mean loss"},
       {"validation and margin",
        {{"val Recall@1", epoch_x, epochs_.column("recall_at_1")},
         {"violating share", epoch_x, epochs_.column("violating_share")}},
        "epoch",
        "Recall@1 / share of tuples"}});
}

}  // namespace lidarpr::train
