// Typed, path-aware access to a parsed JSON document. Every accessor either returns a
// checked value or throws a SceneError whose message starts with the JSON path of the
// offending key and ends with the value that was found:
//   "time.dt: must be > 0, got -0.01"
//   "gravity: must be an array of 3 numbers, got \"down\""
#pragma once

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "drape/error.hpp"
#include "drape/scene.hpp"

namespace drape::scene_json {

using Json = nlohmann::json;

// Parses strict JSON: syntax errors carry line and column (prefixed by `source_name`),
// duplicate keys and numbers that overflow to infinity (1e400) are refused with the path
// of the key.
Json parse_strict(const std::string& text, const std::string& source_name);

// "key" appended to a path ("" -> "key", "time" -> "time.dt"); an index ("particles[1]").
std::string child_path(const std::string& parent, std::string_view key);
std::string index_path(const std::string& parent, std::size_t index);

// A short rendering of a value for messages: strings quoted, arrays as "[0, 0, 0]",
// long containers cut with "...".
std::string describe(const Json& value);

// Throws SceneError("<path>: <what>").
[[noreturn]] void fail(const std::string& path, const std::string& what);

// The candidate closest to `word` (case-insensitive edit distance, transpositions count
// one), when it is close enough to be a plausible typo.
std::optional<std::string> closest_name(std::string_view word, const std::vector<std::string>& candidates);

// " (did you mean \"x\"?)" or "".
std::string did_you_mean(std::string_view word, const std::vector<std::string>& candidates);

// One JSON value and where it sits in the document.
class Node {
 public:
  Node(const Json& value, std::string path) : value_(&value), path_(std::move(path)) {}

  const Json& json() const { return *value_; }
  const std::string& path() const { return path_; }
  std::string got() const { return "got " + describe(*value_); }
  [[noreturn]] void fail(const std::string& what) const { scene_json::fail(path_, what); }

  double number() const;                 // a finite number
  std::int64_t integer() const;          // integral number in int64 range
  std::uint64_t unsigned_integer() const;  // integral number >= 0
  bool boolean() const;
  std::string string() const;
  Vec3 vec3() const;                     // array of 3 finite numbers
  Vec3 nonzero_direction() const;        // a non-zero vec3, normalised

  // Range-checked numbers: "must be > 0, got -0.01".
  double positive() const;
  double non_negative() const;
  double in_range(double lo, double hi) const;  // lo <= x <= hi
  std::int64_t integer_at_least(std::int64_t lo) const;

  // Array access; `what` names the element kind for the type error ("an array of ...").
  const Json::array_t& array(const char* what = "an array") const;
  Node element(std::size_t index) const;

  // Looks `name` up in a table of named values (backend, integrator, ...).
  template <class E, std::size_t N>
  E enumerated(const std::pair<const char*, E> (&table)[N]) const;

 private:
  [[noreturn]] void fail_enumerated(const std::string& name, const std::vector<std::string>& names) const;

  const Json* value_;
  std::string path_;
};

// A JSON object with a fixed set of known keys. Construction refuses a non-object and
// any key outside `known_keys` (with a "did you mean" suggestion), so that a typo is
// reported before the consequences of the missing key are.
class ObjectReader {
 public:
  ObjectReader(const Node& node, std::vector<std::string> known_keys);

  const std::string& path() const { return path_; }
  bool has(std::string_view key) const;
  std::optional<Node> find(std::string_view key) const;
  Node require(std::string_view key) const;  // "time.dt: required key is missing"
  // Exactly one of `keys` present: returns its name. Errors name the object path.
  std::string require_one_of(std::initializer_list<std::string_view> keys) const;
  // Refuses `b` when `a` is present as well.
  void forbid_together(std::string_view a, std::string_view b) const;

  // Optional values with defaults.
  double number_or(std::string_view key, double fallback) const;
  double positive_or(std::string_view key, double fallback) const;
  double non_negative_or(std::string_view key, double fallback) const;
  double in_range_or(std::string_view key, double lo, double hi, double fallback) const;
  Vec3 vec3_or(std::string_view key, const Vec3& fallback) const;
  Vec3 direction_or(std::string_view key, const Vec3& fallback) const;
  bool boolean_or(std::string_view key, bool fallback) const;
  std::uint64_t unsigned_or(std::string_view key, std::uint64_t fallback) const;

 private:
  const Json* object_;
  std::string path_;
  std::vector<std::string> known_keys_;
};

// ---- implementation of the template ---------------------------------------------------

template <class E, std::size_t N>
E Node::enumerated(const std::pair<const char*, E> (&table)[N]) const {
  const std::string name = string();
  std::vector<std::string> names;
  for (const auto& [n, value] : table) {
    if (name == n) return value;
    names.emplace_back(n);
  }
  fail_enumerated(name, names);
}

}  // namespace drape::scene_json
