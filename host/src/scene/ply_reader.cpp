// PLY vertices: ascii and binary_little_endian, vertex properties x y z and optional
// vx vy vz of any scalar type; other properties and elements are skipped.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
#include <optional>
#include <sstream>

#include <fmt/format.h>

#include "scene/point_file.hpp"

namespace drape::scene_sources {

namespace {

enum class Scalar { Int8, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

std::optional<Scalar> scalar_from_name(const std::string& name) {
  static const std::pair<const char*, Scalar> kNames[] = {
      {"char", Scalar::Int8},     {"int8", Scalar::Int8},       {"uchar", Scalar::Uint8},
      {"uint8", Scalar::Uint8},   {"short", Scalar::Int16},     {"int16", Scalar::Int16},
      {"ushort", Scalar::Uint16}, {"uint16", Scalar::Uint16},   {"int", Scalar::Int32},
      {"int32", Scalar::Int32},   {"uint", Scalar::Uint32},     {"uint32", Scalar::Uint32},
      {"float", Scalar::Float32}, {"float32", Scalar::Float32}, {"double", Scalar::Float64},
      {"float64", Scalar::Float64},
  };
  for (const auto& [n, s] : kNames) {
    if (name == n) return s;
  }
  return std::nullopt;
}

std::size_t scalar_size(Scalar s) {
  switch (s) {
    case Scalar::Int8: case Scalar::Uint8: return 1;
    case Scalar::Int16: case Scalar::Uint16: return 2;
    case Scalar::Int32: case Scalar::Uint32: case Scalar::Float32: return 4;
    case Scalar::Float64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Scalar type = Scalar::Float32;
  bool is_list = false;
  Scalar count_type = Scalar::Uint8;  // lists only
};

struct Element {
  std::string name;
  std::int64_t count = 0;
  std::vector<Property> properties;
};

enum class Format { Ascii, BinaryLittleEndian };

struct Header {
  Format format = Format::Ascii;
  std::vector<Element> elements;
  std::size_t data_offset = 0;  // first byte after "end_header\n"
  int data_line = 0;            // line number of the first ascii data line
};

class PlyError {
 public:
  explicit PlyError(const std::string& shown_name) : shown_name_(shown_name) {}
  [[noreturn]] void operator()(const std::string& what) const {
    throw PointFileError(fmt::format("\"{}\": invalid PLY: {}", shown_name_, what));
  }

 private:
  const std::string& shown_name_;
};

Header parse_header(const std::string& bytes, const PlyError& error) {
  Header header;
  std::size_t pos = 0;
  int line_number = 0;
  bool saw_format = false;
  for (;;) {
    const std::size_t end = bytes.find('\n', pos);
    if (end == std::string::npos) error("the header has no end_header line");
    std::string line = bytes.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = end + 1;
    ++line_number;

    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (line_number == 1) {
      if (keyword != "ply") error("the file does not start with \"ply\"");
      continue;
    }
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") break;
    if (keyword == "format") {
      std::string name;
      words >> name;
      if (name == "ascii") {
        header.format = Format::Ascii;
      } else if (name == "binary_little_endian") {
        header.format = Format::BinaryLittleEndian;
      } else {
        error(fmt::format("line {}: format \"{}\" is not supported (ascii or binary_little_endian)", line_number, name));
      }
      saw_format = true;
    } else if (keyword == "element") {
      Element element;
      if (!(words >> element.name >> element.count) || element.count < 0) {
        error(fmt::format("line {}: expected \"element <name> <count>\"", line_number));
      }
      header.elements.push_back(element);
    } else if (keyword == "property") {
      if (header.elements.empty()) error(fmt::format("line {}: property before any element", line_number));
      Property property;
      std::string type;
      words >> type;
      if (type == "list") {
        std::string count_type, item_type;
        words >> count_type >> item_type >> property.name;
        const auto ct = scalar_from_name(count_type), it = scalar_from_name(item_type);
        if (!ct || !it || property.name.empty()) error(fmt::format("line {}: bad list property", line_number));
        property.is_list = true;
        property.count_type = *ct;
        property.type = *it;
      } else {
        words >> property.name;
        const auto t = scalar_from_name(type);
        if (!t || property.name.empty()) error(fmt::format("line {}: unknown property type \"{}\"", line_number, type));
        property.type = *t;
      }
      header.elements.back().properties.push_back(property);
    } else {
      error(fmt::format("line {}: unknown header line \"{}\"", line_number, line));
    }
  }
  if (!saw_format) error("the header has no format line");
  header.data_offset = pos;
  header.data_line = line_number + 1;
  return header;
}

// Reads scalars one at a time from the data section, whatever its encoding.
class DataReader {
 public:
  DataReader(const std::string& bytes, const Header& header, const PlyError& error)
      : bytes_(bytes), pos_(header.data_offset), line_(header.data_line), format_(header.format), error_(error) {}

  double read(Scalar type) { return format_ == Format::Ascii ? read_ascii() : read_binary(type); }

 private:
  double read_ascii() {
    while (pos_ < bytes_.size() && std::isspace(static_cast<unsigned char>(bytes_[pos_]))) {
      if (bytes_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ >= bytes_.size()) error_("the file ends before all vertices are read");
    std::size_t end = pos_;
    while (end < bytes_.size() && !std::isspace(static_cast<unsigned char>(bytes_[end]))) ++end;
    // from_chars: the same digits give the same double whatever the process locale.
    const char* first = bytes_.data() + pos_;
    const char* last = bytes_.data() + end;
    if (first != last && *first == '+') ++first;
    double x = 0.0;
    const auto [stop, ec] = std::from_chars(first, last, x);
    if (ec != std::errc() || stop != last) {
      error_(fmt::format("line {}: \"{}\" is not a number", line_, bytes_.substr(pos_, std::min<std::size_t>(end - pos_, 32))));
    }
    pos_ = end;
    return x;
  }

  double read_binary(Scalar type) {
    const std::size_t size = scalar_size(type);
    if (pos_ + size > bytes_.size()) error_("the file ends before all vertices are read");
    // Assemble little-endian bytes explicitly: correct on any host.
    std::uint64_t bits = 0;
    for (std::size_t b = 0; b < size; ++b) {
      bits |= static_cast<std::uint64_t>(static_cast<unsigned char>(bytes_[pos_ + b])) << (8 * b);
    }
    pos_ += size;
    switch (type) {
      case Scalar::Int8: return static_cast<std::int8_t>(bits);
      case Scalar::Uint8: return static_cast<std::uint8_t>(bits);
      case Scalar::Int16: return static_cast<std::int16_t>(bits);
      case Scalar::Uint16: return static_cast<std::uint16_t>(bits);
      case Scalar::Int32: return static_cast<std::int32_t>(bits);
      case Scalar::Uint32: return static_cast<std::uint32_t>(bits);
      case Scalar::Float32: {
        const auto word = static_cast<std::uint32_t>(bits);
        float f;
        std::memcpy(&f, &word, sizeof f);
        return f;
      }
      case Scalar::Float64: {
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return d;
      }
    }
    return 0.0;
  }

  const std::string& bytes_;
  std::size_t pos_;
  int line_;
  Format format_;
  const PlyError& error_;
};

std::optional<std::size_t> property_index(const Element& element, const char* name) {
  for (std::size_t i = 0; i < element.properties.size(); ++i) {
    if (element.properties[i].name == name && !element.properties[i].is_list) return i;
  }
  return std::nullopt;
}

bool all_finite(const Vec3& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

PointCloud parse_ply(const std::string& bytes, const std::string& shown_name, std::int64_t max_points) {
  const PlyError error(shown_name);
  const Header header = parse_header(bytes, error);

  std::size_t vertex_element = header.elements.size();
  for (std::size_t e = 0; e < header.elements.size(); ++e) {
    if (header.elements[e].name == "vertex") vertex_element = e;
  }
  if (vertex_element == header.elements.size()) error("no \"vertex\" element");
  const Element& vertex = header.elements[vertex_element];
  if (vertex.count == 0) error("the vertex element is empty");
  if (vertex.count > max_points) {
    error(fmt::format("{} vertices, over the limit of {} particles", vertex.count, max_points));
  }

  // A header may claim any count: check it against the bytes actually there before
  // allocating (each value takes at least its binary size, or a digit and a separator).
  std::size_t min_vertex_bytes = 0;
  for (const Property& property : vertex.properties) {
    min_vertex_bytes += header.format == Format::Ascii ? 2 : scalar_size(property.is_list ? property.count_type
                                                                                        : property.type);
  }
  const double available = static_cast<double>(bytes.size() - header.data_offset) + 1.0;  // + 1: no final separator
  if (static_cast<double>(vertex.count) * static_cast<double>(min_vertex_bytes) > available) {
    error(fmt::format("the header announces {} vertices, more than the file holds", vertex.count));
  }

  std::array<std::optional<std::size_t>, 3> xyz{property_index(vertex, "x"), property_index(vertex, "y"),
                                                property_index(vertex, "z")};
  std::array<std::optional<std::size_t>, 3> vxyz{property_index(vertex, "vx"), property_index(vertex, "vy"),
                                                 property_index(vertex, "vz")};
  if (!xyz[0] || !xyz[1] || !xyz[2]) error("the vertex element needs scalar properties x, y and z");
  const int velocity_components = (vxyz[0] ? 1 : 0) + (vxyz[1] ? 1 : 0) + (vxyz[2] ? 1 : 0);
  if (velocity_components != 0 && velocity_components != 3) {
    error("the vertex element has some of vx, vy, vz: give all three or none");
  }
  const bool has_velocities = velocity_components == 3;

  DataReader reader(bytes, header, error);
  // Elements before "vertex" (rare, but legal) are read and dropped.
  for (std::size_t e = 0; e < vertex_element; ++e) {
    for (std::int64_t n = 0; n < header.elements[e].count; ++n) {
      for (const Property& property : header.elements[e].properties) {
        const double items = property.is_list ? reader.read(property.count_type) : 1.0;
        for (double i = 0; i < items; ++i) reader.read(property.type);
      }
    }
  }

  PointCloud cloud;
  cloud.positions.resize(static_cast<std::size_t>(vertex.count));
  if (has_velocities) cloud.velocities.resize(cloud.positions.size());
  std::vector<double> values(vertex.properties.size());
  for (std::size_t v = 0; v < cloud.positions.size(); ++v) {
    for (std::size_t p = 0; p < vertex.properties.size(); ++p) {
      const Property& property = vertex.properties[p];
      if (property.is_list) {
        const double items = reader.read(property.count_type);
        for (double i = 0; i < items; ++i) reader.read(property.type);
      } else {
        values[p] = reader.read(property.type);
      }
    }
    for (int axis = 0; axis < 3; ++axis) {
      cloud.positions[v][axis] = values[*xyz[axis]];
      if (has_velocities) cloud.velocities[v][axis] = values[*vxyz[axis]];
    }
    const bool finite = all_finite(cloud.positions[v]) && (!has_velocities || all_finite(cloud.velocities[v]));
    if (!finite) error(fmt::format("vertex {} has a non-finite position or velocity", v));
  }
  return cloud;
}

}  // namespace drape::scene_sources
