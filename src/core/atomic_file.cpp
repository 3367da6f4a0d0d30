#include "core/atomic_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <mutex>
#include <set>
#include <system_error>
#include <utility>

#include "core/error.h"
#include "core/interrupt.h"

namespace fs = std::filesystem;

namespace scatree {
namespace {
std::atomic<unsigned> g_counter{0};

using FileId = std::pair<std::uint64_t, std::uint64_t>;  // device, inode
std::mutex g_inputs_mutex;
std::multiset<FileId> g_inputs;

bool identity(const fs::path& path, FileId& id) {
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) return false;
  id = {static_cast<std::uint64_t>(info.st_dev), static_cast<std::uint64_t>(info.st_ino)};
  return true;
}
}  // namespace

void ProtectedInputs::add(const fs::path& path) {
  FileId id;
  if (!identity(path, id)) return;
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  g_inputs.insert(id);
  ids_.push_back(id);
}

ProtectedInputs::~ProtectedInputs() {
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  for (const FileId& id : ids_) g_inputs.erase(g_inputs.find(id));
}

bool is_protected_input(const fs::path& path) {
  FileId id;
  if (!identity(path, id)) return false;
  std::lock_guard<std::mutex> lock(g_inputs_mutex);
  return g_inputs.count(id) > 0;
}

std::string output_problem(const fs::path& path) {
  for (char c : path.string()) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return "its name holds a control character (such as NUL)";
  }
  if (is_protected_input(path)) return "it is an input of this run (inputs are never touched)";
  return {};
}

AtomicFile::AtomicFile(fs::path final_path) : final_(std::move(final_path)) {
  if (const std::string problem = output_problem(final_); !problem.empty()) {
    throw RuntimeError("refusing to write " + final_.string() + ": " + problem);
  }
  if (final_.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(final_.parent_path(), ec);
    if (ec) {
      throw RuntimeError("cannot create folder " + final_.parent_path().string() + ": " +
                         ec.message());
    }
  }
  std::string extension = final_.extension().string();
  if (extension.size() > 16) extension.clear();
  const std::string name = ".scatree-tmp-" + std::to_string(::getpid()) + "-" +
                           std::to_string(g_counter.fetch_add(1)) + extension;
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
  if (const std::string problem = output_problem(final_); !problem.empty()) {
    throw RuntimeError("refusing to write " + final_.string() + ": " + problem);
  }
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
