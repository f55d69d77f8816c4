// Output files that appear whole or not at all. The data goes to an anonymous file in the
// target's folder (O_TMPFILE), which commit() links into place: a process that fails or is
// killed, even by SIGKILL, leaves nothing. Where the filesystem has no anonymous files, it goes
// to "<path>.partial", removed on failure and, once the command line's handlers are installed,
// on SIGINT and SIGTERM. Every failure of the machine (no such folder, no permission, a full
// disk, a folder where the file should be) is an InputError that says what to do.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string_view>
#include <vector>

namespace critter {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Drops what was written unless commit() succeeded.
  ~AtomicFile();

  void write(std::string_view bytes);
  void write(const void* data, std::size_t size);
  // Moves the write position to an absolute byte offset (to patch a header).
  void seek(long offset);
  // Writes out what is buffered, so that commit() has only to put the file in place.
  void flush();
  // Flushes and closes the file and puts it in place of the target.
  void commit();

  const std::filesystem::path& path() const { return path_; }

 private:
  [[noreturn]] void fail(const char* doing, int error) const;

  std::filesystem::path path_;
  std::filesystem::path temporary_;  // the named temporary file, empty for an anonymous one
  std::FILE* file_ = nullptr;
  int slot_ = -1;  // its registration for removal on a signal
};

// Writes a whole text file atomically.
void write_file_atomically(const std::filesystem::path& path, std::string_view text);

// Creates a folder (and its parents) for a command's output, and removes the folders it
// created when destroyed before keep(), and on SIGINT or SIGTERM (if they are empty then).
class OutputFolder {
 public:
  explicit OutputFolder(const std::filesystem::path& folder);
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder();
  void keep();

 private:
  std::vector<std::filesystem::path> created_;  // outermost first
  std::vector<int> slots_;
};

}  // namespace critter
