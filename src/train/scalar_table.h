#pragma once
/// \file
/// A table of scalars with named columns (the per-step and per-epoch logs), rendered as
/// CSV and parsed back when a run resumes. Torch-free.

#include <cstddef>
#include <string>
#include <vector>

namespace lidarpr::train {

class ScalarTable {
 public:
  ScalarTable() = default;
  explicit ScalarTable(std::vector<std::string> columns);

  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<double>>& rows() const { return rows_; }
  std::size_t size() const { return rows_.size(); }
  bool empty() const { return rows_.empty(); }

  /// Appends a row; it must have one value per column.
  void add_row(std::vector<double> values);
  /// The values of column `name` (throws InternalError for an unknown column).
  std::vector<double> column(const std::string& name) const;
  /// Drops the rows whose `name` value is greater than `limit` (rows logged after the
  /// checkpoint a run resumes from).
  void drop_rows_after(const std::string& name, double limit);

  /// Header line and one line per row (up to 9 significant digits; NaN as "nan").
  std::string to_csv() const;
  /// Parses to_csv() output; throws lidarpr::Error naming `origin` and the line for a
  /// header other than `columns` or a malformed value.
  static ScalarTable from_csv(const std::string& text, const std::vector<std::string>& columns,
                              const std::string& origin);

 private:
  std::size_t index_of(const std::string& name) const;

  std::vector<std::string> columns_;
  std::vector<std::vector<double>> rows_;
};

}  // namespace lidarpr::train
