// Checkpoint files (drape run --checkpoint-every N / --resume DIR) and the little
// binary encoder they are written with.
//
// File layout (all integers little-endian, as the host stores them; x86-64 and arm64):
//   offset 0   8 bytes  magic "DRAPECKP"
//   offset 8   u32      format version (kCheckpointVersion)
//   offset 12  u32      0 (reserved)
//   offset 16  u64      payload size in bytes
//   offset 24  u64      FNV-1a 64 checksum of the payload
//   offset 32  payload  (ByteWriter encoding: what the CLI and Simulation::save_state put)
// A checkpoint is only readable by the same drape format version; it restores a run
// byte-for-byte only on the same backend and build.
#pragma once

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string>
#include <type_traits>
#include <vector>

#include "drape/error.hpp"

namespace drape {

inline constexpr char kCheckpointMagic[8] = {'D', 'R', 'A', 'P', 'E', 'C', 'K', 'P'};
inline constexpr std::uint32_t kCheckpointVersion = 1;
inline constexpr std::size_t kCheckpointHeaderSize = 32;

std::uint64_t fnv1a64(const void* data, std::size_t size);

// Appends plain values, strings and vectors of trivially copyable values.
class ByteWriter {
 public:
  template <typename T>
  void put(const T& value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void put_string(const std::string& s) {
    put<std::uint64_t>(s.size());
    out_.append(s);
  }
  template <typename T>
  void put_vector(const std::vector<T>& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    put<std::uint64_t>(v.size());
    if (!v.empty()) out_.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
  }
  const std::string& bytes() const { return out_; }

 private:
  std::string out_;
};

// Reads what ByteWriter wrote; running past the end throws Error(BadInput) naming
// `what` (the file) and "truncated".
class ByteReader {
 public:
  ByteReader(const std::string& bytes, std::string what) : in_(bytes), what_(std::move(what)) {}
  template <typename T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    need(sizeof(T));
    T value;
    std::memcpy(&value, in_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string get_string() {
    const auto size = get<std::uint64_t>();
    need(size);
    std::string s = in_.substr(pos_, size);
    pos_ += size;
    return s;
  }
  template <typename T>
  std::vector<T> get_vector() {
    const auto count = get<std::uint64_t>();
    if (count > (in_.size() - pos_) / sizeof(T)) fail("truncated (a vector runs past the end)");
    std::vector<T> v(count);
    if (count) std::memcpy(v.data(), in_.data() + pos_, count * sizeof(T));
    pos_ += count * sizeof(T);
    return v;
  }
  bool at_end() const { return pos_ == in_.size(); }
  [[noreturn]] void fail(const std::string& why) const {
    throw Error(ExitCode::BadInput, "checkpoint " + what_ + ": " + why);
  }

 private:
  void need(std::uint64_t size) const {
    if (size > in_.size() - pos_) fail("truncated (the payload ends early)");
  }
  const std::string& in_;
  std::string what_;
  std::size_t pos_ = 0;
};

// Writes header + payload to `path` atomically and durably (fsync, rename, fsync of the
// folder). When `keep_previous` names a path and `path` exists, the old file is renamed
// there just before the new one takes its place.
void write_checkpoint_file(const std::filesystem::path& path, const std::string& payload,
                           const std::filesystem::path& keep_previous = {});

// The payload of a checkpoint file, after checking its magic, version, size and
// checksum; any problem throws Error(BadInput) naming the file and the cause.
std::string read_checkpoint_file(const std::filesystem::path& path);

}  // namespace drape
