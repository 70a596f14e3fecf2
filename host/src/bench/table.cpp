#include "bench/table.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "output/atomic_file.hpp"

namespace drape::bench {

void Table::add(std::vector<Cell> row) {
  if (row.size() != columns_.size())
    throw std::logic_error(fmt::format("Table::add: {} cells for {} columns", row.size(), columns_.size()));
  rows_.push_back(std::move(row));
}

std::size_t Table::column(const std::string& name) const {
  for (std::size_t i = 0; i < columns_.size(); ++i)
    if (columns_[i] == name) return i;
  throw std::logic_error("Table: no column " + name);
}

namespace {

// Numbers round-trip (17 significant digits); non-finite ones are written as inf/nan,
// which gnuplot and spreadsheets read.
std::string csv_cell(const Cell& c) {
  if (const auto* s = std::get_if<std::string>(&c)) {
    if (s->find_first_of(",\"\n") == std::string::npos) return *s;
    std::string q = "\"";
    for (char ch : *s) q += ch == '"' ? std::string("\"\"") : std::string(1, ch);
    return q + "\"";
  }
  if (const auto* i = std::get_if<std::int64_t>(&c)) return std::to_string(*i);
  return fmt::format("{:.17g}", std::get<double>(c));
}

}  // namespace

std::string Table::csv() const {
  std::string out;
  for (std::size_t i = 0; i < columns_.size(); ++i) out += (i ? "," : "") + columns_[i];
  out += '\n';
  for (const auto& row : rows_) {
    for (std::size_t i = 0; i < row.size(); ++i) out += (i ? "," : "") + csv_cell(row[i]);
    out += '\n';
  }
  return out;
}

std::string Table::json(const std::string& meta_json) const {
  nlohmann::ordered_json doc;
  doc["meta"] = meta_json.empty() ? nlohmann::ordered_json::object() : nlohmann::ordered_json::parse(meta_json);
  doc["rows"] = nlohmann::ordered_json::array();
  for (const auto& row : rows_) {
    nlohmann::ordered_json r;
    for (std::size_t i = 0; i < row.size(); ++i) {
      const Cell& c = row[i];
      if (const auto* s = std::get_if<std::string>(&c)) r[columns_[i]] = *s;
      else if (const auto* n = std::get_if<std::int64_t>(&c)) r[columns_[i]] = *n;
      else if (std::isfinite(std::get<double>(c))) r[columns_[i]] = std::get<double>(c);
      else r[columns_[i]] = nullptr;  // JSON has no inf/nan: null means "diverged / none"
    }
    doc["rows"].push_back(std::move(r));
  }
  return doc.dump(1) + "\n";
}

void write_table(const std::filesystem::path& dir, const std::string& name, const Table& table,
                 const std::string& meta_json) {
  write_file_atomically(dir / (name + ".csv"), table.csv());
  write_file_atomically(dir / (name + ".json"), table.json(meta_json));
}

double as_double(const Cell& c) {
  if (const auto* i = std::get_if<std::int64_t>(&c)) return static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(&c)) return *d;
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace drape::bench
