#include "houdini_like_graph/disk_cache.h"

#include <cerrno>
#include <cstring>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"
#include "core/regular_file.h"

namespace fs = std::filesystem;

namespace scatree::graph {
namespace {

constexpr char kMagic[16] = {'S', 'C', 'A', 'T', 'R', 'E', 'E', '-', 'C', 'A', 'C', 'H', 'E', '/', '2', '\n'};

void put_u64(std::string& out, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>(value >> (8 * i));
}

std::uint64_t get_u64(std::string_view in, std::size_t offset) {
  std::uint64_t value = 0;
  for (int i = 0; i < 8; ++i) value |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[offset + i])) << (8 * i);
  return value;
}

// Layout: magic, kind, key (2 x u64), payload size, payload hash (2 x u64), payload.
constexpr std::size_t kHeaderSize = sizeof(kMagic) + 8 * 6;

// Reads a regular file (no link, device or FIFO) of exactly `expected` bytes, or fails.
bool read_regular_file(const fs::path& path, std::string& bytes, std::string& problem) {
  const RegularFile file(path, false);
  if (const int error = file.open_error()) {
    if (error != ENOENT) problem = "cannot open: " + std::string(std::strerror(error));
    return false;
  }
  if (!file.regular()) {
    problem = "not a regular file";
    return false;
  }
  char header[kHeaderSize];
  int error = 0;
  if (file.size() < kHeaderSize || file.read_at(header, kHeaderSize, 0, error) != kHeaderSize) {
    problem = "bad header";
    return false;
  }
  const std::uint64_t payload = get_u64(std::string_view(header, kHeaderSize), sizeof(kMagic) + 24);
  if (payload != file.size() - kHeaderSize) {
    problem = "its size does not match its header";
    return false;
  }
  bytes.resize(static_cast<std::size_t>(file.size()));
  if (file.read_at(bytes.data(), bytes.size(), 0, error) != bytes.size()) {
    problem = "truncated";
    return false;
  }
  return true;
}

}  // namespace

DiskCache::DiskCache(fs::path folder) : folder_(std::move(folder)) {
  std::error_code ec;
  fs::create_directories(folder_, ec);
  if (ec) throw RuntimeError("cannot create the cache folder " + folder_.string() + ": " + ec.message());
}

fs::path DiskCache::entry_path(const Hash128& hash) const {
  const std::string hex = hash.hex();
  return folder_ / hex.substr(0, 2) / (hex + ".bin");
}

DataPtr decode_cache_entry(std::string_view bytes, const Hash128& key, DataKind kind, std::string* problem) {
  auto damaged = [&](const std::string& why) -> DataPtr {
    if (problem) *problem = why;
    return nullptr;
  };
  if (bytes.size() < kHeaderSize || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) return damaged("bad header");
  const std::size_t at = sizeof(kMagic);
  if (get_u64(bytes, at) != static_cast<std::uint64_t>(kind)) return damaged("wrong kind");
  if (get_u64(bytes, at + 8) != key.high || get_u64(bytes, at + 16) != key.low) return damaged("wrong key");
  if (get_u64(bytes, at + 24) != bytes.size() - kHeaderSize) return damaged("truncated");
  const std::string_view payload = bytes.substr(kHeaderSize);
  const Hash128 check = hash_bytes(payload);
  if (get_u64(bytes, at + 32) != check.high || get_u64(bytes, at + 40) != check.low) return damaged("checksum");
  std::istringstream stream{std::string(payload)};
  try {
    DataPtr data = load_data(kind, stream);
    if (stream.peek() != std::istringstream::traits_type::eof()) return damaged("trailing bytes");
    return data;
  } catch (const std::exception& e) {
    return damaged(e.what());
  }
}

std::string encode_cache_entry(const Hash128& key, const Data& data) {
  std::ostringstream payload_stream;
  data.save(payload_stream);
  const std::string payload = payload_stream.str();
  const Hash128 check = hash_bytes(payload);
  std::string bytes(kMagic, sizeof(kMagic));
  put_u64(bytes, static_cast<std::uint64_t>(data.kind()));
  put_u64(bytes, key.high);
  put_u64(bytes, key.low);
  put_u64(bytes, payload.size());
  put_u64(bytes, check.high);
  put_u64(bytes, check.low);
  bytes += payload;
  return bytes;
}

DataPtr DiskCache::load(const Hash128& hash, DataKind kind) const {
  const fs::path path = entry_path(hash);
  std::string bytes, problem;
  DataPtr data;
  if (read_regular_file(path, bytes, problem)) data = decode_cache_entry(bytes, hash, kind, &problem);
  if (!data && !problem.empty()) log_warning("cache entry " + path.string() + " is damaged (" + problem + "); cooking again");
  return data;
}

bool DiskCache::store(const Hash128& hash, const Data& data, std::string* problem) const {
  try {
    write_file_atomically(entry_path(hash), encode_cache_entry(hash, data));
    return true;
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    if (problem) *problem = e.what();
    return false;
  }
}

}  // namespace scatree::graph
