// Output files that appear whole or not at all: data goes to a temporary file beside the target,
// which commit() renames into place. A run that fails before commit() leaves nothing behind.
#pragma once

#include <cstdio>
#include <filesystem>
#include <string_view>

namespace critter {

class AtomicFile {
 public:
  // Opens "<path>.partial" for binary writing. Throws InputError when it cannot be created
  // (missing folder, no permission).
  explicit AtomicFile(std::filesystem::path path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  // Removes the temporary file unless commit() succeeded.
  ~AtomicFile();

  void write(std::string_view bytes);
  void write(const void* data, std::size_t size);
  // Moves the write position to an absolute byte offset (to patch a header).
  void seek(long offset);
  // Flushes, closes and renames the temporary file to the target path.
  void commit();

  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::filesystem::path temporary_;
  std::FILE* file_ = nullptr;
};

// Writes a whole text file atomically.
void write_file_atomically(const std::filesystem::path& path, std::string_view text);

}  // namespace critter
