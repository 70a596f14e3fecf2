#include "output/checkpoint_file.hpp"

#include <fmt/format.h>

#include <fstream>
#include <sstream>
#include <system_error>

#include "output/atomic_file.hpp"

namespace drape {

std::uint64_t fnv1a64(const void* data, std::size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = 14695981039346656037ull;
  for (std::size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

void write_checkpoint_file(const std::filesystem::path& path, const std::string& payload,
                           const std::filesystem::path& keep_previous) {
  ByteWriter header;
  for (char c : kCheckpointMagic) header.put(c);
  header.put<std::uint32_t>(kCheckpointVersion);
  header.put<std::uint32_t>(0);
  header.put<std::uint64_t>(payload.size());
  header.put<std::uint64_t>(fnv1a64(payload.data(), payload.size()));
  AtomicFileWriter out(path, Durability::Durable);
  out.write(header.bytes());
  out.write(payload);
  if (!keep_previous.empty()) {
    std::error_code ec;
    if (std::filesystem::exists(path, ec)) {
      std::filesystem::rename(path, keep_previous, ec);
      if (ec)
        throw Error(ExitCode::Failure, fmt::format("cannot rename {} to {}: {}", path.string(),
                                                   keep_previous.string(), ec.message()));
    }
  }
  out.commit();
}

std::string read_checkpoint_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  auto fail = [&](const std::string& why) -> void {
    throw Error(ExitCode::BadInput, fmt::format("checkpoint {}: {}", name, why));
  };
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) fail("no such checkpoint file (or not a regular file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot be opened");
  std::ostringstream buf;
  buf << in.rdbuf();
  const std::string bytes = buf.str();
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kCheckpointMagic, 8) != 0)
    fail("bad magic (not a drape checkpoint: the file does not start with \"DRAPECKP\")");
  if (bytes.size() < kCheckpointHeaderSize) fail("truncated (the header is incomplete)");
  ByteReader header(bytes, name);
  for (int k = 0; k < 8; ++k) header.get<char>();
  const auto version = header.get<std::uint32_t>();
  if (version != kCheckpointVersion)
    fail(fmt::format("unsupported format version {} (this drape reads version {})", version, kCheckpointVersion));
  header.get<std::uint32_t>();
  const auto size = header.get<std::uint64_t>();
  const auto checksum = header.get<std::uint64_t>();
  const std::uint64_t have = bytes.size() - kCheckpointHeaderSize;
  if (have < size) fail(fmt::format("truncated ({} payload bytes of {})", have, size));
  if (have > size) fail(fmt::format("{} unexpected bytes after the payload", have - size));
  std::string payload = bytes.substr(kCheckpointHeaderSize);
  const std::uint64_t actual = fnv1a64(payload.data(), payload.size());
  if (actual != checksum)
    fail(fmt::format("checksum mismatch (stored {:016x}, computed {:016x}): the file is corrupt", checksum, actual));
  return payload;
}

}  // namespace drape
