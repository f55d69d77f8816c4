#include "util/atomic_file.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "critter/error.hpp"

namespace critter {

AtomicFile::AtomicFile(std::filesystem::path path)
    : path_(std::move(path)), temporary_(path_.string() + ".partial") {
  file_ = std::fopen(temporary_.c_str(), "wb");
  if (file_ == nullptr) {
    throw InputError(
        fmt::format("cannot write {}: {}; check that its folder exists and is writable",
                    path_.string(), std::strerror(errno)));
  }
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) {
    std::fclose(file_);
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
}

void AtomicFile::write(std::string_view bytes) {
  write(bytes.data(), bytes.size());
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (size > 0 && std::fwrite(data, 1, size, file_) != size) {
    throw std::runtime_error(
        fmt::format("writing {} failed: {}", temporary_.string(), std::strerror(errno)));
  }
}

void AtomicFile::seek(long offset) {
  if (std::fseek(file_, offset, SEEK_SET) != 0) {
    throw std::runtime_error(
        fmt::format("seeking in {} failed: {}", temporary_.string(), std::strerror(errno)));
  }
}

void AtomicFile::commit() {
  std::FILE* file = file_;
  file_ = nullptr;
  bool ok = std::fflush(file) == 0;
  ok = std::fclose(file) == 0 && ok;
  std::error_code error;
  if (ok) std::filesystem::rename(temporary_, path_, error);
  if (!ok || error) {
    std::filesystem::remove(temporary_, error);
    throw std::runtime_error(fmt::format("could not finish writing {}", path_.string()));
  }
}

void write_file_atomically(const std::filesystem::path& path, std::string_view text) {
  AtomicFile file(path);
  file.write(text);
  file.commit();
}

}  // namespace critter
