#include "output/atomic_file.hpp"

#include <cerrno>
#include <cstring>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <fmt/format.h>

#include "drape/error.hpp"

namespace drape {
namespace {

constexpr std::size_t kBufferBytes = std::size_t{1} << 20;

// Makes the rename itself durable. Best effort: some file systems refuse fsync on a
// directory, and the file's own data is already safe by then.
void sync_directory(const std::filesystem::path& dir) noexcept {
  const int fd = ::open(dir.empty() ? "." : dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  (void)::fsync(fd);
  ::close(fd);
}

}  // namespace

AtomicFileWriter::AtomicFileWriter(std::filesystem::path path, Durability durability)
    : path_(std::move(path)), durability_(durability) {
  temp_path_ = path_;
  temp_path_ += fmt::format(".tmp-{}", static_cast<long>(::getpid()));
  fd_ = ::open(temp_path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) fail("cannot create", errno);
  buffer_.reserve(kBufferBytes);
}

AtomicFileWriter::~AtomicFileWriter() {
  if (!committed_) discard();
}

void AtomicFileWriter::write(const void* data, std::size_t size) {
  if (fd_ < 0) fail("write after close of", EBADF);
  const char* bytes = static_cast<const char*>(data);
  if (buffer_.size() + size > kBufferBytes) flush_buffer();
  if (size >= kBufferBytes) {
    // Too big to be worth copying: send it straight through.
    buffer_.assign(bytes, size);
    flush_buffer();
    return;
  }
  buffer_.append(bytes, size);
}

void AtomicFileWriter::flush_buffer() {
  const char* p = buffer_.data();
  std::size_t left = buffer_.size();
  while (left > 0) {
    const ssize_t n = ::write(fd_, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write", errno);
    }
    if (n == 0) fail("cannot write", EIO);  // no progress: would spin forever
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  buffer_.clear();
}

void AtomicFileWriter::commit() {
  if (committed_) return;
  flush_buffer();
  if (durability_ == Durability::Durable && ::fsync(fd_) != 0) fail("cannot sync", errno);
  const int fd = fd_;
  fd_ = -1;
  if (::close(fd) != 0) fail("cannot close", errno);
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) fail("cannot rename into place", errno);
  committed_ = true;
  if (durability_ == Durability::Durable) sync_directory(path_.parent_path());
}

void AtomicFileWriter::discard() noexcept {
  if (fd_ >= 0) {
    ::close(fd_);
    fd_ = -1;
  }
  ::unlink(temp_path_.c_str());
}

void AtomicFileWriter::fail(const char* what, int error_number) {
  discard();
  throw Error(ExitCode::Failure,
              fmt::format("{} {}: {}", what, path_.string(), std::strerror(error_number)));
}

void write_file_atomically(const std::filesystem::path& path, std::string_view contents, Durability durability) {
  AtomicFileWriter file(path, durability);
  file.write(contents);
  file.commit();
}

}  // namespace drape
