// CSV points: a header row naming the columns (x, y, z required; vx, vy, vz optional;
// any other column, such as an id, ignored), then one row per particle in order.
#include <array>
#include <charconv>
#include <cmath>
#include <optional>

#include <fmt/format.h>

#include "scene/point_file.hpp"

namespace drape::scene_sources {

namespace {

std::string_view trim(std::string_view s) {
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r'; };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  // Spreadsheets quote header names: "x","y","z".
  if (s.size() >= 2 && s.front() == '"' && s.back() == '"') s = s.substr(1, s.size() - 2);
  return s;
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  for (;;) {
    const auto comma = line.find(',');
    fields.push_back(trim(line.substr(0, comma)));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

// from_chars: locale-independent, and it must consume the whole field.
std::optional<double> parse_number(std::string_view field) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  double x = 0.0;
  const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), x);
  if (ec != std::errc() || end != field.data() + field.size() || !std::isfinite(x)) return std::nullopt;
  return x;
}

// Splits text into lines, numbering them from 1, skipping blank lines.
class LineReader {
 public:
  explicit LineReader(const std::string& text) : text_(text) {}
  bool next(std::string_view& line) {
    while (pos_ < text_.size()) {
      const auto end = std::min(text_.find('\n', pos_), text_.size());
      line = std::string_view(text_).substr(pos_, end - pos_);
      pos_ = end + 1;
      ++number_;
      if (!trim(line).empty()) return true;
    }
    return false;
  }
  int number() const { return number_; }

 private:
  const std::string& text_;
  std::size_t pos_ = 0;
  int number_ = 0;
};

}  // namespace

PointCloud parse_csv(const std::string& text, const std::string& shown_name, std::int64_t max_points) {
  const auto error = [&](int line, const std::string& what) {
    throw PointFileError(fmt::format("\"{}\": invalid CSV: line {}: {}", shown_name, line, what));
  };

  LineReader lines(text);
  std::string_view line;
  if (!lines.next(line)) throw PointFileError(fmt::format("\"{}\": invalid CSV: the file is empty", shown_name));
  std::string_view header_line = line;
  if (header_line.substr(0, 3) == "\xEF\xBB\xBF") header_line.remove_prefix(3);  // UTF-8 byte order mark
  const auto header = split_fields(header_line);

  const auto column = [&](std::string_view name) -> std::optional<std::size_t> {
    for (std::size_t i = 0; i < header.size(); ++i) {
      if (header[i] == name) return i;
    }
    return std::nullopt;
  };
  const std::array<std::optional<std::size_t>, 3> xyz{column("x"), column("y"), column("z")};
  const std::array<std::optional<std::size_t>, 3> vxyz{column("vx"), column("vy"), column("vz")};
  if (!xyz[0] || !xyz[1] || !xyz[2]) {
    error(lines.number(), "the header row must name columns x, y and z");
  }
  const int velocity_columns = (vxyz[0] ? 1 : 0) + (vxyz[1] ? 1 : 0) + (vxyz[2] ? 1 : 0);
  if (velocity_columns != 0 && velocity_columns != 3) {
    error(lines.number(), "the header row names some of vx, vy, vz: give all three or none");
  }
  const bool has_velocities = velocity_columns == 3;

  PointCloud cloud;
  while (lines.next(line)) {
    const auto fields = split_fields(line);
    if (fields.size() != header.size()) {
      error(lines.number(), fmt::format("{} fields, but the header names {} columns", fields.size(), header.size()));
    }
    if (static_cast<std::int64_t>(cloud.positions.size()) >= max_points) {
      error(lines.number(), fmt::format("more than {} rows, over the particle limit", max_points));
    }
    const auto read = [&](std::size_t index) {
      const auto x = parse_number(fields[index]);
      if (!x) error(lines.number(), fmt::format("column {}: \"{}\" is not a finite number", header[index], fields[index]));
      return *x;
    };
    cloud.positions.push_back({read(*xyz[0]), read(*xyz[1]), read(*xyz[2])});
    if (has_velocities) cloud.velocities.push_back({read(*vxyz[0]), read(*vxyz[1]), read(*vxyz[2])});
  }
  if (cloud.positions.empty()) error(lines.number(), "no data rows after the header");
  return cloud;
}

}  // namespace drape::scene_sources
