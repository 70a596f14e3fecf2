// Atomic file replacement: readers (ParaView watching a folder, a script polling
// stats.json) see either the old file or the complete new one, never a half-written
// one, and a crash leaves at worst a NAME.tmp-<pid> beside it.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace drape {

// How far commit() goes. The rename alone is atomic against a killed process, which is
// what frames and stats need (an fsync per frame costs ~15 ms on a VM disk: more than the
// step). Checkpoints, which must survive a power cut, ask for Durable.
enum class Durability { AtomicRename, Durable };

// Streams into DIR/NAME.tmp-<pid>; commit() renames it over DIR/NAME (after fsync when
// Durable).
// Destroyed without commit() (an exception on the way), the temp file is removed and
// NAME is untouched. Every failure throws drape::Error(Failure) naming the path and
// strerror.
class AtomicFileWriter {
 public:
  explicit AtomicFileWriter(std::filesystem::path path, Durability durability = Durability::AtomicRename);
  ~AtomicFileWriter();
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;

  void write(const void* data, std::size_t size);
  void write(std::string_view text) { write(text.data(), text.size()); }
  void commit();

  const std::filesystem::path& path() const { return path_; }

 private:
  void flush_buffer();
  void discard() noexcept;
  [[noreturn]] void fail(const char* what, int error_number);

  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  int fd_ = -1;
  bool committed_ = false;
  Durability durability_;
  // Large frames are written in chunks, so a writer never holds a whole file in memory.
  std::string buffer_;
};

// The whole contents at once.
void write_file_atomically(const std::filesystem::path& path, std::string_view contents,
                           Durability durability = Durability::AtomicRename);

}  // namespace drape
