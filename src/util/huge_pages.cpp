#include "util/huge_pages.hpp"

#include <sys/auxv.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#if defined(__GLIBC__)
#include <gnu/libc-version.h>
#include <malloc.h>
#endif

namespace critter::detail {

std::optional<std::string> tunables_for_huge_pages(const char* tunables, std::string_view policy) {
  if (policy.find("[madvise]") == std::string_view::npos) return std::nullopt;
  const std::string_view current = tunables == nullptr ? std::string_view() : tunables;
  if (current.find("glibc.malloc.hugetlb") != std::string_view::npos) return std::nullopt;
  std::string value(current);
  if (!value.empty()) value += ':';
  value += "glibc.malloc.hugetlb=1";
  return value;
}

void restart_with_huge_pages(char** argv) {
#if defined(__GLIBC__) && defined(__linux__)
  int major = 0, minor = 0;
  if (std::sscanf(gnu_get_libc_version(), "%d.%d", &major, &minor) != 2) return;
  if (major < 2 || (major == 2 && minor < 35)) return;
  // A privileged process has its GLIBC_TUNABLES dropped: asking again would never end.
  if (::getauxval(AT_SECURE) != 0) return;
  std::ifstream file("/sys/kernel/mm/transparent_hugepage/enabled");
  const std::string policy((std::istreambuf_iterator<char>(file)),
                           std::istreambuf_iterator<char>());
  const std::optional<std::string> tunables =
      tunables_for_huge_pages(std::getenv("GLIBC_TUNABLES"), policy);
  if (!tunables) return;
  // The executable by its own path, not as /proc/self/exe, whose name ("exe") the process would
  // then take in ps, top and pkill. A binary replaced or removed meanwhile is not started.
  std::error_code error;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error || !std::filesystem::is_regular_file(self, error)) return;
  if (::setenv("GLIBC_TUNABLES", tunables->c_str(), 1) != 0) return;
  ::execv(self.c_str(), argv);
#else
  (void)argv;
#endif
}

bool pad_the_heaps() {
#if defined(__GLIBC__)
  return ::mallopt(M_TOP_PAD, static_cast<int>(kHeapPadBytes)) == 1;
#else
  return false;
#endif
}

HeapKeepsBigBlocks::HeapKeepsBigBlocks() {
#if defined(__GLIBC__)
  ::mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
}

HeapKeepsBigBlocks::~HeapKeepsBigBlocks() {
#if defined(__GLIBC__)
  ::mallopt(M_MMAP_THRESHOLD, 128 << 10);
#endif
}

}  // namespace critter::detail
