#include "scene/json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <set>

#include <fmt/format.h>

namespace drape::scene_json {

// ---- strict parsing -------------------------------------------------------------------

namespace {

// A SAX pass before the DOM parse. nlohmann silently turns 1e400 into inf and keeps the
// last of duplicate keys; both hide mistakes, and only here are the original number text
// and the key order still known. It tracks the JSON path to name the key in the error.
class StrictnessCheck {
 public:
  explicit StrictnessCheck(const std::string& source_name) : source_name_(source_name) {}

  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(Json::number_integer_t) { return value(); }
  bool number_unsigned(Json::number_unsigned_t) { return value(); }
  bool number_float(Json::number_float_t x, const std::string& text) {
    value();
    if (!std::isfinite(x)) fail(current_path(), fmt::format("must be finite, got {}", text));
    return true;
  }
  bool string(std::string&) { return value(); }
  bool binary(Json::binary_t&) { return value(); }

  bool start_object(std::size_t) {
    value();
    frames_.push_back(Frame{false, 0, {}, {}});
    return true;
  }
  bool key(std::string& name) {
    Frame& frame = frames_.back();
    frame.key = name;
    if (!frame.seen_keys.insert(name).second) fail(current_path(), "duplicate key");
    return true;
  }
  bool end_object() {
    frames_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    value();
    frames_.push_back(Frame{true, 0, {}, {}});
    return true;
  }
  bool end_array() {
    frames_.pop_back();
    return true;
  }

  bool parse_error(std::size_t, const std::string& token, const nlohmann::detail::exception& error) {
    // nlohmann reports a number beyond double range (1e400) as out_of_range 406 here,
    // before the value is delivered: name the key it was meant for.
    if (error.id == kNumberOverflow) {
      value();
      fail(current_path(), fmt::format("must be finite, got {}", token));
    }
    // Drop nlohmann's "[json.exception.parse_error.101] " tag; keep "parse error at line
    // 3, column 5: ...".
    std::string message = error.what();
    if (!message.empty() && message.front() == '[') {
      const auto end = message.find("] ");
      if (end != std::string::npos) message.erase(0, end + 2);
    }
    throw SceneError(fmt::format("{}: invalid JSON: {}", source_name_, message));
  }

 private:
  struct Frame {
    bool is_array;
    std::size_t next_index;  // arrays: index of the next element
    std::string key;         // objects: the key whose value is being read
    std::set<std::string> seen_keys;
  };

  static constexpr int kNumberOverflow = 406;

  // Called as each value starts; inside an array it claims the next index.
  bool value() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().next_index;
    return true;
  }

  std::string current_path() const {
    std::string path;
    for (const Frame& frame : frames_) {
      path = frame.is_array ? index_path(path, frame.next_index - 1) : child_path(path, frame.key);
    }
    return path.empty() ? source_name_ : path;
  }

  const std::string& source_name_;
  std::vector<Frame> frames_;
};

}  // namespace

Json parse_strict(const std::string& text, const std::string& source_name) {
  StrictnessCheck check(source_name);
  Json::sax_parse(text, &check);
  // The check pass has already refused every syntax error, so this parse succeeds.
  return Json::parse(text);
}

// ---- paths, messages and suggestions ------------------------------------------------

std::string child_path(const std::string& parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return parent + "." + std::string(key);
}

std::string index_path(const std::string& parent, std::size_t index) {
  return fmt::format("{}[{}]", parent, index);
}

namespace {

constexpr std::size_t kMaxDescribedLength = 80;

void append_description(const Json& value, std::string& out) {
  if (out.size() > kMaxDescribedLength) return;
  if (value.is_array()) {
    out += '[';
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (i > 0) out += ", ";
      if (out.size() > kMaxDescribedLength) {
        out += "...";
        break;
      }
      append_description(value[i], out);
    }
    out += ']';
  } else if (value.is_object()) {
    out += value.empty() ? "{}" : "{...}";
  } else {
    std::string text = value.dump();
    if (text.size() > kMaxDescribedLength) text = text.substr(0, kMaxDescribedLength) + "...";
    out += text;
  }
}

std::string lowercase(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

// Optimal string alignment distance: Levenshtein plus adjacent transpositions, so that
// "veloctiy" is one edit from "velocity".
std::size_t edit_distance(const std::string& a, const std::string& b) {
  const std::size_t n = a.size(), m = b.size();
  std::vector<std::vector<std::size_t>> d(n + 1, std::vector<std::size_t>(m + 1));
  for (std::size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    for (std::size_t j = 1; j <= m; ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[n][m];
}

}  // namespace

std::string describe(const Json& value) {
  std::string out;
  append_description(value, out);
  return out;
}

void fail(const std::string& path, const std::string& what) { throw SceneError(path + ": " + what); }

std::optional<std::string> closest_name(std::string_view word, const std::vector<std::string>& candidates) {
  // Allow about one edit per three characters: "dtt" -> "dt", but not "boxes" -> "name".
  const std::size_t allowed = std::clamp<std::size_t>(word.size() / 3, 1, 3);
  const std::string lowered = lowercase(word);
  std::optional<std::string> best;
  std::size_t best_distance = allowed + 1;
  for (const std::string& candidate : candidates) {
    const std::size_t distance = edit_distance(lowered, lowercase(candidate));
    if (distance < best_distance) {
      best_distance = distance;
      best = candidate;
    }
  }
  return best;
}

std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates) {
  const auto best = closest_name(word, candidates);
  return best ? fmt::format(" (did you mean \"{}\"?)", *best) : std::string();
}

// ---- Node ---------------------------------------------------------------------------

double Node::number() const {
  if (!value_->is_number()) fail("must be a number, " + got());
  const double x = value_->get<double>();
  if (!std::isfinite(x)) fail("must be finite, " + got());
  return x;
}

std::int64_t Node::integer() const {
  if (value_->is_number_integer()) {
    if (value_->is_number_unsigned() &&
        value_->get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
      fail("must be an integer below 2^63, " + got());
    }
    return value_->get<std::int64_t>();
  }
  // 1e6 is a fine way to write a step count; 10.5 is not an integer.
  const double x = number();
  if (x != std::floor(x)) fail("must be an integer, " + got());
  if (std::fabs(x) >= 9.2e18) fail("must be an integer below 2^63, " + got());
  return static_cast<std::int64_t>(x);
}

std::uint64_t Node::unsigned_integer() const {
  if (value_->is_number_unsigned()) return value_->get<std::uint64_t>();
  const std::int64_t x = integer();
  if (x < 0) fail("must be an integer >= 0, " + got());
  return static_cast<std::uint64_t>(x);
}

bool Node::boolean() const {
  if (!value_->is_boolean()) fail("must be true or false, " + got());
  return value_->get<bool>();
}

std::string Node::string() const {
  if (!value_->is_string()) fail("must be a string, " + got());
  return value_->get<std::string>();
}

Vec3 Node::vec3() const {
  const auto is_finite_number = [](const Json& x) { return x.is_number() && std::isfinite(x.get<double>()); };
  if (!value_->is_array() || value_->size() != 3 || !std::all_of(value_->begin(), value_->end(), is_finite_number)) {
    fail("must be an array of 3 numbers, " + got());
  }
  return {(*value_)[0].get<double>(), (*value_)[1].get<double>(), (*value_)[2].get<double>()};
}

Vec3 Node::nonzero_direction() const {
  const Vec3 v = vec3();
  const double length = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  // Also refuses vectors so short (1e-200) that squaring underflows.
  if (!(length > 0.0) || !std::isfinite(length)) fail("must be a non-zero vector, " + got());
  return {v[0] / length, v[1] / length, v[2] / length};
}

double Node::positive() const {
  const double x = number();
  if (!(x > 0.0)) fail("must be > 0, " + got());
  return x;
}

double Node::non_negative() const {
  const double x = number();
  if (!(x >= 0.0)) fail("must be >= 0, " + got());
  return x;
}

double Node::in_range(double lo, double hi) const {
  const double x = number();
  if (!(x >= lo && x <= hi)) fail(fmt::format("must be in [{}, {}], {}", lo, hi, got()));
  return x;
}

std::int64_t Node::integer_at_least(std::int64_t lo) const {
  const std::int64_t x = integer();
  if (x < lo) fail(fmt::format("must be an integer >= {}, {}", lo, got()));
  return x;
}

const Json::array_t& Node::array(const char* what) const {
  if (!value_->is_array()) fail(fmt::format("must be {}, {}", what, got()));
  return value_->get_ref<const Json::array_t&>();
}

Node Node::element(std::size_t index) const { return Node((*value_)[index], index_path(path_, index)); }

void Node::fail_enumerated(const std::string& name, const std::vector<std::string>& names) const {
  fail(fmt::format("unknown value \"{}\"{}; expected one of {}", name, did_you_mean(name, names),
                   fmt::join(names, ", ")));
}

// ---- ObjectReader -------------------------------------------------------------------

ObjectReader::ObjectReader(const Node& node, std::vector<std::string> known_keys)
    : object_(&node.json()), path_(node.path()), known_keys_(std::move(known_keys)) {
  if (!object_->is_object()) node.fail("must be an object, " + node.got());
  for (const auto& item : object_->items()) {
    if (std::find(known_keys_.begin(), known_keys_.end(), item.key()) == known_keys_.end()) {
      // No close name: list the keys this object takes, so the fix is in the message.
      const std::string hint = did_you_mean(item.key(), known_keys_);
      fail(child_path(path_, item.key()),
           "unknown key" + (hint.empty() ? fmt::format("; this object takes {}", fmt::join(known_keys_, ", ")) : hint));
    }
  }
}

bool ObjectReader::has(std::string_view key) const { return object_->contains(std::string(key)); }

std::optional<Node> ObjectReader::find(std::string_view key) const {
  const auto it = object_->find(std::string(key));
  if (it == object_->end()) return std::nullopt;
  return Node(*it, child_path(path_, key));
}

Node ObjectReader::require(std::string_view key) const {
  auto node = find(key);
  if (!node) fail(child_path(path_, key), "required key is missing");
  return *node;
}

std::string ObjectReader::require_one_of(std::initializer_list<std::string_view> keys) const {
  std::vector<std::string> present, quoted;
  for (const auto key : keys) {
    quoted.push_back(fmt::format("\"{}\"", key));
    if (has(key)) present.emplace_back(key);
  }
  const std::string path = path_.empty() ? "scene" : path_;
  if (present.empty()) fail(path, fmt::format("needs one of {}, got none", fmt::join(quoted, ", ")));
  if (present.size() > 1) {
    fail(child_path(path_, present[1]),
         fmt::format("cannot be given together with {}; give exactly one of {}", child_path(path_, present[0]),
                     fmt::join(quoted, ", ")));
  }
  return present.front();
}

void ObjectReader::forbid_together(std::string_view a, std::string_view b) const {
  if (has(a) && has(b)) {
    fail(child_path(path_, b), fmt::format("cannot be given together with {}", child_path(path_, a)));
  }
}

double ObjectReader::number_or(std::string_view key, double fallback) const {
  const auto node = find(key);
  return node ? node->number() : fallback;
}

double ObjectReader::positive_or(std::string_view key, double fallback) const {
  const auto node = find(key);
  return node ? node->positive() : fallback;
}

double ObjectReader::non_negative_or(std::string_view key, double fallback) const {
  const auto node = find(key);
  return node ? node->non_negative() : fallback;
}

double ObjectReader::in_range_or(std::string_view key, double lo, double hi, double fallback) const {
  const auto node = find(key);
  return node ? node->in_range(lo, hi) : fallback;
}

Vec3 ObjectReader::vec3_or(std::string_view key, const Vec3& fallback) const {
  const auto node = find(key);
  return node ? node->vec3() : fallback;
}

Vec3 ObjectReader::direction_or(std::string_view key, const Vec3& fallback) const {
  const auto node = find(key);
  return node ? node->nonzero_direction() : fallback;
}

bool ObjectReader::boolean_or(std::string_view key, bool fallback) const {
  const auto node = find(key);
  return node ? node->boolean() : fallback;
}

std::uint64_t ObjectReader::unsigned_or(std::string_view key, std::uint64_t fallback) const {
  const auto node = find(key);
  return node ? node->unsigned_integer() : fallback;
}

}  // namespace drape::scene_json
