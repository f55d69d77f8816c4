// Transparent huge pages for the big arrays (internal). Pass 1's pairwise sums and the
// formation's m x m matrices are tens of megabytes each, filled once and read a few times: in
// 4 KB pages, a 48 x 48 eye spends a fifth of its run on page faults and TLB misses. A kernel
// whose policy is "madvise" gives huge pages only to memory that asks for them, and glibc's
// malloc asks when its tunable glibc.malloc.hugetlb is 1, which glibc reads as the process
// starts; so the command line starts itself again with it set.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace critter::detail {

// The GLIBC_TUNABLES value under which malloc asks for huge pages, given the process's value
// (nullptr when unset) and the kernel's policy (the text of
// /sys/kernel/mm/transparent_hugepage/enabled, the chosen one in brackets); nullopt when there
// is nothing to ask: the tunable is set already (to 0 too, which is how a user refuses them),
// or the policy gives huge pages to all memory ("always") or to none ("never"), or is unknown.
std::optional<std::string> tunables_for_huge_pages(const char* tunables, std::string_view policy);

// Starts the program again (the same executable and arguments) with those tunables, when there
// are some, glibc knows the tunable (2.35 and later) and the process is not privileged; returns
// when it does not, or when starting again fails (the process then goes on as it is).
void restart_with_huge_pages(char** argv);

// The padding malloc adds each time its main heap grows, and that every heap keeps when memory
// is freed (M_TOP_PAD).
inline constexpr std::size_t kHeapPadBytes = std::size_t{16} << 20;

// Has glibc's malloc grow its main heap by kHeapPadBytes more than asked, and every heap (each
// thread's too) keep as much free at its top rather than give it back: the CSV reader's threads
// free and take blocks of a megabyte over and over, and a heap that shrank and grew again at
// each was faulted in anew, page by page. Returns whether malloc took the setting (false with
// another malloc). For a program's main, before its threads start: the library leaves its
// host's malloc alone.
bool pad_the_heaps();

// While it lives, malloc takes blocks of up to 32 MB from its heaps rather than mapping each
// afresh (M_MMAP_THRESHOLD, which pad_the_heaps' setting fixes at glibc's 128 KB): for a reader
// opened again and again, as `learn --timings` times the reading, whose buffers of some
// megabytes would otherwise be faulted in anew at each open (each fresh huge page about 2 ms
// here) and make the reading's ceiling up to five times too low. For a program's main thread,
// like pad_the_heaps; nothing with another malloc.
class HeapKeepsBigBlocks {
 public:
  HeapKeepsBigBlocks();
  ~HeapKeepsBigBlocks();
  HeapKeepsBigBlocks(const HeapKeepsBigBlocks&) = delete;
  HeapKeepsBigBlocks& operator=(const HeapKeepsBigBlocks&) = delete;
};

}  // namespace critter::detail
