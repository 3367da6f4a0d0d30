#include "houdini_like_graph/disk_cache.h"

#include <cerrno>
#include <cstring>
#include <algorithm>
#include <fstream>
#include <sstream>
#include <vector>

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

// The checks of an entry's header, for `key` and `kind`, with `payload` bytes after it: empty when
// it is sound.
std::string header_problem(std::string_view header, const Hash128& key, DataKind kind, std::uint64_t payload) {
  if (header.size() < kHeaderSize || std::memcmp(header.data(), kMagic, sizeof(kMagic)) != 0) return "bad header";
  const std::size_t at = sizeof(kMagic);
  if (get_u64(header, at) != static_cast<std::uint64_t>(kind)) return "wrong kind";
  if (get_u64(header, at + 8) != key.high || get_u64(header, at + 16) != key.low) return "wrong key";
  if (get_u64(header, at + 24) != payload) return "truncated";
  return {};
}

// Reads bytes in place, without a copy.
class ViewBuf : public std::streambuf {
 public:
  explicit ViewBuf(std::string_view bytes) {
    char* begin = const_cast<char*>(bytes.data());
    setg(begin, begin, begin + bytes.size());
  }
};

// Reads `size` bytes of a file from `offset`, a block at a time, hashing them as they pass: a
// payload is never held whole beside what is decoded from it.
class HashingFileBuf : public std::streambuf {
 public:
  HashingFileBuf(const RegularFile& file, std::uint64_t offset, std::uint64_t size)
      : file_(file), at_(offset), end_(offset + size), block_(std::min<std::uint64_t>(size, 1 << 20)) {}
  Hash128 digest() const { return hash_.digest(); }
  bool failed() const { return failed_; }

 protected:
  int_type underflow() override {
    if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
    if (at_ >= end_ || failed_) return traits_type::eof();
    const std::size_t want = static_cast<std::size_t>(std::min<std::uint64_t>(block_.size(), end_ - at_));
    int error = 0;
    const std::size_t got = file_.read_at(block_.data(), want, at_, error);
    if (got != want) failed_ = true;
    if (got == 0) return traits_type::eof();
    hash_.update(block_.data(), got);
    at_ += got;
    setg(block_.data(), block_.data(), block_.data() + got);
    return traits_type::to_int_type(*gptr());
  }

 private:
  const RegularFile& file_;
  std::uint64_t at_, end_;
  std::vector<char> block_;
  ByteStreamHash hash_;
  bool failed_ = false;
};

// Writes through to a file's buffer, hashing and counting what passes.
class HashingWriteBuf : public std::streambuf {
 public:
  explicit HashingWriteBuf(std::streambuf& to) : to_(to) {}
  Hash128 digest() const { return hash_.digest(); }
  std::uint64_t size() const { return size_; }

 protected:
  std::streamsize xsputn(const char* bytes, std::streamsize count) override {
    const std::streamsize put = to_.sputn(bytes, count);
    if (put > 0) hash_.update(bytes, static_cast<std::size_t>(put)), size_ += static_cast<std::uint64_t>(put);
    return put;
  }
  int_type overflow(int_type c) override {
    if (traits_type::eq_int_type(c, traits_type::eof())) return traits_type::not_eof(c);
    const char byte = traits_type::to_char_type(c);
    return xsputn(&byte, 1) == 1 ? c : traits_type::eof();
  }

 private:
  std::streambuf& to_;
  ByteStreamHash hash_;
  std::uint64_t size_ = 0;
};

// Decodes a payload from `stream`, which must end where the payload does.
DataPtr decode_payload(std::istream& stream, DataKind kind, std::string& problem) {
  try {
    DataPtr data = load_data(kind, stream);
    if (stream.peek() != std::istream::traits_type::eof()) {
      problem = "trailing bytes";
      return nullptr;
    }
    return data;
  } catch (const std::exception& e) {
    problem = e.what();
    return nullptr;
  }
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
  std::string why = header_problem(bytes, key, kind, bytes.size() < kHeaderSize ? 0 : bytes.size() - kHeaderSize);
  const std::string_view payload = why.empty() ? bytes.substr(kHeaderSize) : std::string_view();
  if (why.empty()) {
    const Hash128 check = hash_bytes(payload);
    if (get_u64(bytes, sizeof(kMagic) + 32) != check.high || get_u64(bytes, sizeof(kMagic) + 40) != check.low) why = "checksum";
  }
  DataPtr data;
  if (why.empty()) {
    ViewBuf view(payload);
    std::istream stream(&view);
    data = decode_payload(stream, kind, why);
  }
  if (problem) *problem = why;
  return data;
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
  std::string problem;
  DataPtr data = [&]() -> DataPtr {
    const RegularFile file(path, false);
    if (const int error = file.open_error()) {
      if (error != ENOENT) problem = "cannot open: " + std::string(std::strerror(error));
      return nullptr;
    }
    if (!file.regular()) {
      problem = "not a regular file";
      return nullptr;
    }
    char header[kHeaderSize];
    int error = 0;
    if (file.size() < kHeaderSize || file.read_at(header, kHeaderSize, 0, error) != kHeaderSize) {
      problem = "bad header";
      return nullptr;
    }
    const std::string_view head(header, kHeaderSize);
    if (get_u64(head, sizeof(kMagic) + 24) != file.size() - kHeaderSize) {
      problem = "its size does not match its header";
      return nullptr;
    }
    problem = header_problem(head, hash, kind, file.size() - kHeaderSize);
    if (!problem.empty()) return nullptr;
    // Decoded as it is read and checked at the end: the payload decoders refuse any bytes
    // without harm (fuzz_cache forges entries with a right checksum), and what a wrong checksum
    // decoded is thrown away.
    HashingFileBuf payload(file, kHeaderSize, file.size() - kHeaderSize);
    std::istream stream(&payload);
    DataPtr decoded = decode_payload(stream, kind, problem);
    if (!decoded) return nullptr;
    if (payload.failed()) {
      problem = "truncated";
      return nullptr;
    }
    const Hash128 check = payload.digest();
    if (get_u64(head, sizeof(kMagic) + 32) != check.high || get_u64(head, sizeof(kMagic) + 40) != check.low) {
      problem = "checksum";
      return nullptr;
    }
    return decoded;
  }();
  if (!data && !problem.empty()) log_warning("cache entry " + path.string() + " is damaged (" + problem + "); cooking again");
  return data;
}

bool DiskCache::store(const Hash128& hash, const Data& data, std::string* problem) const {
  try {
    // Streamed to the file, its size and checksum filled in after: an entry is never held in
    // memory beside the data it encodes.
    AtomicFile file(entry_path(hash));
    std::ofstream out(file.temporary_path(), std::ios::binary | std::ios::trunc);
    if (!out) throw RuntimeError("cannot write " + file.temporary_path().string());
    std::string header(kMagic, sizeof(kMagic));
    put_u64(header, static_cast<std::uint64_t>(data.kind()));
    put_u64(header, hash.high);
    put_u64(header, hash.low);
    header.append(24, '\0');  // size and checksum, once known
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    HashingWriteBuf through(*out.rdbuf());
    {
      std::ostream payload(&through);
      data.save(payload);
      payload.flush();
      if (!payload) throw RuntimeError("cannot write " + file.temporary_path().string());
    }
    std::string tail;
    put_u64(tail, through.size());
    const Hash128 check = through.digest();
    put_u64(tail, check.high);
    put_u64(tail, check.low);
    out.seekp(static_cast<std::streamoff>(sizeof(kMagic) + 24));
    out.write(tail.data(), static_cast<std::streamsize>(tail.size()));
    out.close();
    if (!out) throw RuntimeError("cannot write " + file.temporary_path().string() + " (is the disk full?)");
    file.commit();
    return true;
  } catch (const Interrupted&) {
    throw;
  } catch (const std::exception& e) {
    if (problem) *problem = e.what();
    return false;
  }
}

}  // namespace scatree::graph
