// A results table: named columns, rows of numbers or text. One table is written both as
// CSV (for spreadsheets and gnuplot) and as JSON (an array of row objects, for scripts),
// so the two files can never disagree.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <variant>
#include <vector>

namespace drape::bench {

using Cell = std::variant<std::string, double, std::int64_t>;

class Table {
 public:
  explicit Table(std::vector<std::string> columns) : columns_(std::move(columns)) {}
  // Cells in column order; throws std::logic_error on a count mismatch.
  void add(std::vector<Cell> row);
  const std::vector<std::string>& columns() const { return columns_; }
  const std::vector<std::vector<Cell>>& rows() const { return rows_; }
  std::size_t column(const std::string& name) const;  // index; throws when absent

  std::string csv() const;
  // `meta` (a JSON object text, e.g. device and commit) goes beside the rows.
  std::string json(const std::string& meta_json) const;

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<Cell>> rows_;
};

// Writes DIR/NAME.csv and DIR/NAME.json (atomically).
void write_table(const std::filesystem::path& dir, const std::string& name, const Table& table,
                 const std::string& meta_json);

double as_double(const Cell& c);  // numbers as double; text: NaN

}  // namespace drape::bench
