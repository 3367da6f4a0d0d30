#include "core/interrupt.h"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <mutex>

#include "core/error.h"

namespace scatree {
namespace {

constexpr int kMaxTemporaryFiles = 256;
constexpr std::size_t kMaxPath = 4096;

std::atomic<int> g_signals{0};
// Written under g_table_mutex, read by the signal handler: a slot is published by setting its
// flag after the path is complete, so the handler never reads a half-written path.
char g_paths[kMaxTemporaryFiles][kMaxPath];
std::atomic<bool> g_used[kMaxTemporaryFiles];
std::mutex g_table_mutex;

extern "C" void on_signal(int) {
  if (g_signals.fetch_add(1) >= 1) {
    for (int i = 0; i < kMaxTemporaryFiles; ++i) {
      if (g_used[i].load()) ::unlink(g_paths[i]);
    }
    ::_exit(130);
  }
}

}  // namespace

void install_interrupt_handlers() {
  struct sigaction action;
  std::memset(&action, 0, sizeof(action));
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool interrupted() { return g_signals.load(std::memory_order_relaxed) > 0; }

void throw_if_interrupted() {
  if (interrupted()) throw Interrupted();
}

int register_temporary_file(const std::string& path) {
  if (path.size() + 1 > kMaxPath) return -1;
  std::lock_guard<std::mutex> lock(g_table_mutex);
  for (int i = 0; i < kMaxTemporaryFiles; ++i) {
    if (!g_used[i].load()) {
      std::memcpy(g_paths[i], path.c_str(), path.size() + 1);
      g_used[i].store(true);
      return i;
    }
  }
  return -1;
}

void unregister_temporary_file(int slot) {
  if (slot < 0 || slot >= kMaxTemporaryFiles) return;
  std::lock_guard<std::mutex> lock(g_table_mutex);
  g_used[slot].store(false);
}

}  // namespace scatree
