// Ctrl-C handling. The first SIGINT/SIGTERM sets a flag that long work polls (throw_if_interrupted);
// the unwinding then removes temporary files. A second signal removes every registered temporary
// file from the handler itself and exits with 130 at once.
#pragma once

#include <string>

namespace scatree {

void install_interrupt_handlers();
bool interrupted();
// Throws scatree::Interrupted once a signal has arrived.
void throw_if_interrupted();

// Temporary files that the second signal must remove. Returns a slot, or -1 when the table is full
// (the file is then still removed by normal unwinding).
int register_temporary_file(const std::string& path);
void unregister_temporary_file(int slot);

}  // namespace scatree
