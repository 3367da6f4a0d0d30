#include "core/interrupt.h"

#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <thread>
#include <csignal>
#include <cstring>
#include <mutex>

#include "core/error.h"

namespace scatree {
namespace {

constexpr int kMaxTemporaryFiles = 256;
constexpr std::size_t kMaxPath = 4096;

std::atomic<int> g_signals{0};
std::atomic<bool> g_cancelled{false};
// Written under g_table_mutex, read by the signal handler: a slot is published by setting its
// flag after the path is complete, so the handler never reads a half-written path.
char g_paths[kMaxTemporaryFiles][kMaxPath];
std::atomic<bool> g_used[kMaxTemporaryFiles];
std::mutex g_table_mutex;

constexpr int kMaxChildren = 256;
std::atomic<int> g_children[kMaxChildren];  // process group ids; 0 for a free slot

extern "C" void on_signal(int) {
  const bool second = g_signals.fetch_add(1) >= 1;
  for (int i = 0; i < kMaxChildren; ++i) {
    const int group = g_children[i].load();
    if (group > 0) ::kill(-group, second ? SIGKILL : SIGTERM);
  }
  if (second) {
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

bool interrupted() { return g_signals.load(std::memory_order_relaxed) > 0 || g_cancelled.load(std::memory_order_relaxed); }

bool signalled() { return g_signals.load(std::memory_order_relaxed) > 0; }

void cancel_work() { g_cancelled.store(true); }

void clear_cancellation() { g_cancelled.store(false); }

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

TemporaryFile::TemporaryFile(std::string path) : path_(std::move(path)), slot_(register_temporary_file(path_)) {}

TemporaryFile::~TemporaryFile() {
  if (!keep_) {
    std::error_code ec;
    std::filesystem::remove(path_, ec);
  }
  unregister_temporary_file(slot_);
}

int register_child_group(int process_group) {
  for (int i = 0; i < kMaxChildren; ++i) {
    int expected = 0;
    if (g_children[i].compare_exchange_strong(expected, process_group)) {
      // A signal that arrived before the registration would have missed this group.
      if (interrupted()) ::kill(-process_group, SIGTERM);
      return i;
    }
  }
  return -1;
}

void unregister_child_group(int slot) {
  if (slot >= 0 && slot < kMaxChildren) g_children[slot].store(0);
}

int wait_for_child(int child, const std::function<void()>& poll, double grace_seconds) {
  using Clock = std::chrono::steady_clock;
  int status = 0;
  Clock::time_point stop_sent{};
  bool stopping = false, killed = false;
  for (;;) {
    const pid_t done = ::waitpid(child, &status, WNOHANG);
    if (done == child) break;
    if (done < 0 && errno != EINTR) break;
    if (interrupted()) {
      if (!stopping) {
        ::kill(-child, SIGTERM);
        stopping = true;
        stop_sent = Clock::now();
      } else if (!killed && Clock::now() - stop_sent > std::chrono::duration<double>(grace_seconds)) {
        ::kill(-child, SIGKILL);
        killed = true;
      }
    } else if (poll) {
      poll();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(stopping ? 10 : 50));
  }
  if (stopping) {
    ::kill(-child, SIGKILL);  // whatever the leader left in its group goes with it
    throw Interrupted();
  }
  return status;
}

}  // namespace scatree
