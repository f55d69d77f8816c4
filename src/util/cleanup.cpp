#include "util/cleanup.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>

namespace critter::detail {
namespace {

constexpr int kSlots = 64;
constexpr std::size_t kPathBytes = 4096;

// A slot is taken (1 = file, 2 = folder) only once its path is written, and freed before it is
// reused, so that the handler reads whole paths.
struct Slot {
  std::atomic<int> kind{0};
  char path[kPathBytes];
};
Slot slots[kSlots];
std::atomic<bool> claiming[kSlots];

// Whether signals wait (SignalsHeld), and the one that came meanwhile (0: none).
std::atomic<bool> held{false};
std::atomic<int> pending{0};

void on_signal(int signal) {
  if (held.load()) {
    pending.store(signal);
    return;
  }
  // Files first, then folders from the last created, which may hold them.
  for (auto& slot : slots) {
    if (slot.kind.load() == 1) ::unlink(slot.path);
  }
  for (int k = kSlots; k-- > 0;) {
    if (slots[k].kind.load() == 2) ::rmdir(slots[k].path);
  }
  std::signal(signal, SIG_DFL);
  std::raise(signal);
}

}  // namespace

int remove_on_signal(const std::string& path, bool folder) {
  if (path.size() >= kPathBytes) return -1;
  for (int k = 0; k < kSlots; ++k) {
    bool expected = false;
    if (!claiming[k].compare_exchange_strong(expected, true)) continue;
    std::memcpy(slots[k].path, path.c_str(), path.size() + 1);
    slots[k].kind.store(folder ? 2 : 1);
    return k;
  }
  return -1;
}

void forget(int slot) {
  if (slot < 0 || slot >= kSlots) return;
  slots[slot].kind.store(0);
  claiming[slot].store(false);
}

SignalsHeld::SignalsHeld() {
  held.store(true);
}

SignalsHeld::~SignalsHeld() {
  held.store(false);
  if (const int signal = pending.exchange(0); signal != 0) on_signal(signal);
}

void install_signal_cleanup() {
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
}

}  // namespace critter::detail
