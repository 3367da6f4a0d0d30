#include "core/atomic_file.h"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <system_error>

#include "core/error.h"
#include "core/interrupt.h"

namespace fs = std::filesystem;

namespace scatree {
namespace {
std::atomic<unsigned> g_counter{0};
}

AtomicFile::AtomicFile(fs::path final_path) : final_(std::move(final_path)) {
  if (final_.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(final_.parent_path(), ec);
    if (ec) {
      throw RuntimeError("cannot create folder " + final_.parent_path().string() + ": " +
                         ec.message());
    }
  }
  const std::string name = "." + final_.stem().string() + ".tmp-" + std::to_string(::getpid()) +
                           "-" + std::to_string(g_counter.fetch_add(1)) +
                           final_.extension().string();
  temporary_ = final_.parent_path() / name;
  slot_ = register_temporary_file(temporary_.string());
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temporary_, ec);
  }
  unregister_temporary_file(slot_);
}

void AtomicFile::commit() {
  throw_if_interrupted();
  std::error_code ec;
  fs::rename(temporary_, final_, ec);
  if (ec) throw RuntimeError("cannot write " + final_.string() + ": " + ec.message());
  committed_ = true;
}

void write_file_atomically(const fs::path& path, const std::string& bytes) {
  AtomicFile file(path);
  {
    std::ofstream out(file.temporary_path(), std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw RuntimeError("cannot write " + path.string());
  }
  file.commit();
}

}  // namespace scatree
