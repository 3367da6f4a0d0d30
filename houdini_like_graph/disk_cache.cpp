#include "houdini_like_graph/disk_cache.h"

#include <cstring>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/log.h"

namespace fs = std::filesystem;

namespace scatree::graph {
namespace {

constexpr char kMagic[16] = {'S', 'C', 'A', 'T', 'R', 'E', 'E', '-', 'C', 'A', 'C', 'H', 'E', '/', '1', '\n'};

void put_u64(std::string& out, std::uint64_t value) {
  for (int i = 0; i < 8; ++i) out += static_cast<char>(value >> (8 * i));
}

std::uint64_t get_u64(const std::string& in, std::size_t offset) {
  std::uint64_t value = 0;
  for (int i = 0; i < 8; ++i) value |= static_cast<std::uint64_t>(static_cast<unsigned char>(in[offset + i])) << (8 * i);
  return value;
}

// Layout: magic, kind, key (2 x u64), payload size, payload hash (2 x u64), payload.
constexpr std::size_t kHeaderSize = sizeof(kMagic) + 8 * 6;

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

DataPtr DiskCache::load(const Hash128& hash, DataKind kind) const {
  const fs::path path = entry_path(hash);
  std::ifstream in(path, std::ios::binary);
  if (!in) return nullptr;
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string bytes = buffer.str();
  auto damaged = [&](const std::string& why) -> DataPtr {
    log_warning("cache entry " + path.string() + " is damaged (" + why + "); cooking again");
    return nullptr;
  };
  if (bytes.size() < kHeaderSize || std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) return damaged("bad header");
  std::size_t at = sizeof(kMagic);
  if (get_u64(bytes, at) != static_cast<std::uint64_t>(kind)) return damaged("wrong kind");
  if (get_u64(bytes, at + 8) != hash.high || get_u64(bytes, at + 16) != hash.low) return damaged("wrong key");
  const std::uint64_t size = get_u64(bytes, at + 24);
  if (bytes.size() != kHeaderSize + size) return damaged("truncated");
  const std::string payload = bytes.substr(kHeaderSize);
  const Hash128 check = hash_bytes(payload);
  if (get_u64(bytes, at + 32) != check.high || get_u64(bytes, at + 40) != check.low) return damaged("checksum");
  std::istringstream stream(payload);
  try {
    return load_data(kind, stream);
  } catch (const std::exception& e) {
    return damaged(e.what());
  }
}

void DiskCache::store(const Hash128& hash, const Data& data) const {
  std::ostringstream payload_stream;
  data.save(payload_stream);
  const std::string payload = payload_stream.str();
  const Hash128 check = hash_bytes(payload);
  std::string bytes(kMagic, sizeof(kMagic));
  put_u64(bytes, static_cast<std::uint64_t>(data.kind()));
  put_u64(bytes, hash.high);
  put_u64(bytes, hash.low);
  put_u64(bytes, payload.size());
  put_u64(bytes, check.high);
  put_u64(bytes, check.low);
  bytes += payload;
  write_file_atomically(entry_path(hash), bytes);
}

}  // namespace scatree::graph
