// What a process ended by SIGINT or SIGTERM must not leave behind: temporary files that could
// not be made anonymous (O_TMPFILE) and folders a command created. The command line installs
// the handlers; the library registers paths whether or not they are installed.
#pragma once

#include <string>

namespace critter::detail {

// Registers a path to remove on SIGINT or SIGTERM: a file (unlinked) or a folder (removed when
// empty). Returns a slot for forget(), or -1 when every slot (64) is taken.
int remove_on_signal(const std::string& path, bool folder);
void forget(int slot);

// Installs the SIGINT and SIGTERM handlers: they remove what is registered, then end the
// process as the signal would have.
void install_signal_cleanup();

// While an object of this lives (a command puts its output files in place), SIGINT and SIGTERM
// wait: the handler notes the signal, and the destructor then ends the process as the signal
// would have, the output whole. Not nested.
class SignalsHeld {
 public:
  SignalsHeld();
  ~SignalsHeld();
  SignalsHeld(const SignalsHeld&) = delete;
  SignalsHeld& operator=(const SignalsHeld&) = delete;
};

}  // namespace critter::detail
