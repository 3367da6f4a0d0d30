// Ctrl-C handling. The first SIGINT/SIGTERM sets a flag that long work polls (throw_if_interrupted)
// and asks every registered child process group (POV-Ray) to stop; the unwinding then removes
// temporary files. A second signal kills the children, removes every registered temporary file
// from the handler itself and exits with 130 at once.
#pragma once

#include <functional>
#include <string>

namespace scatree {

void install_interrupt_handlers();
// True after a signal, or while work is cancelled (cancel_work).
bool interrupted();
// True after SIGINT/SIGTERM only: the process itself must stop.
bool signalled();
// A front end that runs one piece of work at a time (the studio's cooks) stops the one under way:
// interrupted() is true, so the work unwinds with Interrupted as after Ctrl-C, and wait_for_child
// stops a child group, until clear_cancellation(). No signal is raised and nothing else is killed.
void cancel_work();
void clear_cancellation();
// Throws scatree::Interrupted once a signal has arrived.
void throw_if_interrupted();

// Temporary files that the second signal must remove. Returns a slot, or -1 when the table is full
// (the file is then still removed by normal unwinding).
int register_temporary_file(const std::string& path);
void unregister_temporary_file(int slot);

// A temporary file registered for its lifetime, and removed at the end of it unless kept.
class TemporaryFile {
 public:
  explicit TemporaryFile(std::string path);
  ~TemporaryFile();
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  const std::string& path() const { return path_; }
  void keep() { keep_ = true; }

 private:
  std::string path_;
  int slot_;
  bool keep_ = false;
};

// Child process groups that a signal must stop: the first signal sends them SIGTERM, the second
// SIGKILL. Returns a slot, or -1 when the table is full.
int register_child_group(int process_group);
void unregister_child_group(int slot);

// Waits for `child` (the leader of its own process group) to exit, polling the interrupt flag.
// When a signal has arrived it stops the group (SIGTERM, then SIGKILL after `grace_seconds`),
// reaps the child and throws Interrupted. Calls `poll` about every 50 ms while it waits. Returns
// the wait status.
int wait_for_child(int child, const std::function<void()>& poll = {}, double grace_seconds = 1.0);

}  // namespace scatree
