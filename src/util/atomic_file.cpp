#include "util/atomic_file.hpp"

#include <fmt/format.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>

#include "critter/error.hpp"
#include "util/cleanup.hpp"

namespace critter {
namespace {

// What to do about an error of the machine.
std::string advice(int error) {
  switch (error) {
    case ENOSPC:
    case EDQUOT:
    case EFBIG:
      return "free some space or write elsewhere";
    case EACCES:
    case EPERM:
    case EROFS:
      return "write somewhere you may write";
    case ENOENT:
    case ENOTDIR:
      return "check that its folder exists";
    case EISDIR:
      return "it is a folder; name a file";
    default:
      return "check the disk and the path";
  }
}

std::filesystem::path folder_of(const std::filesystem::path& path) {
  const auto parent = path.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace

AtomicFile::AtomicFile(std::filesystem::path path) : path_(std::move(path)) {
  std::error_code ignored;
  if (std::filesystem::is_directory(path_, ignored)) fail("write", EISDIR);
  // An anonymous file where the filesystem has them, else a named one beside the target.
  int fd = ::open(folder_of(path_).c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0666);
  if (fd < 0 && (errno == ENOENT || errno == ENOTDIR || errno == EACCES || errno == EROFS ||
                 errno == ENOSPC)) {
    fail("write", errno);
  }
  if (fd < 0) {
    temporary_ = path_.string() + ".partial";
    fd = ::open(temporary_.c_str(), O_CREAT | O_TRUNC | O_WRONLY | O_CLOEXEC, 0666);
    if (fd < 0) fail("write", errno);
    slot_ = detail::remove_on_signal(temporary_.string(), false);
  }
  file_ = ::fdopen(fd, "wb");
  if (file_ == nullptr) {
    const int error = errno;
    ::close(fd);
    fail("write", error);
  }
}

AtomicFile::~AtomicFile() {
  if (file_ != nullptr) std::fclose(file_);
  if (!temporary_.empty()) {
    std::error_code ignored;
    std::filesystem::remove(temporary_, ignored);
  }
  detail::forget(slot_);
}

void AtomicFile::fail(const char* doing, int error) const {
  throw InputError(fmt::format("cannot {} {}: {}; {}", doing, path_.string(), std::strerror(error),
                               advice(error)));
}

void AtomicFile::write(std::string_view bytes) {
  write(bytes.data(), bytes.size());
}

void AtomicFile::write(const void* data, std::size_t size) {
  if (size > 0 && std::fwrite(data, 1, size, file_) != size) fail("write", errno);
}

void AtomicFile::seek(long offset) {
  if (std::fseek(file_, offset, SEEK_SET) != 0) fail("write", errno);
}

void AtomicFile::flush() {
  if (std::fflush(file_) != 0) fail("write", errno);
}

void AtomicFile::commit() {
  flush();
  const int fd = ::fileno(file_);
  std::error_code error;
  if (temporary_.empty()) {
    // Link the anonymous file as the target where there is none; else under a fresh name beside
    // it, then rename it over the target (linkat cannot replace a file).
    const std::string proc = fmt::format("/proc/self/fd/{}", fd);
    if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, path_.c_str(), AT_SYMLINK_FOLLOW) == 0) {
      std::FILE* file = file_;
      file_ = nullptr;
      if (std::fclose(file) != 0) {
        const int closing = errno;
        std::filesystem::remove(path_, error);
        fail("write", closing);
      }
      return;
    }
    if (errno != EEXIST) fail("write", errno);
    std::string name;
    for (int attempt = 0;; ++attempt) {
      name = fmt::format("{}.{}.{}.partial", path_.string(), ::getpid(), attempt);
      if (::linkat(AT_FDCWD, proc.c_str(), AT_FDCWD, name.c_str(), AT_SYMLINK_FOLLOW) == 0) break;
      if (errno != EEXIST || attempt > 100) fail("write", errno);
    }
    temporary_ = name;
    slot_ = detail::remove_on_signal(temporary_.string(), false);
  }
  std::FILE* file = file_;
  file_ = nullptr;
  if (std::fclose(file) != 0) fail("write", errno);
  std::filesystem::rename(temporary_, path_, error);
  if (error) fail("write", error.value());
  temporary_.clear();
  detail::forget(slot_);
  slot_ = -1;
}

void write_file_atomically(const std::filesystem::path& path, std::string_view text) {
  AtomicFile file(path);
  file.write(text);
  file.commit();
}

OutputFolder::OutputFolder(const std::filesystem::path& folder) {
  // The folders that do not exist yet, outermost first.
  std::vector<std::filesystem::path> missing;
  std::error_code error;
  for (auto f = folder; !f.empty() && !std::filesystem::exists(f, error); f = f.parent_path()) {
    missing.insert(missing.begin(), f);
    if (f == f.parent_path()) break;
  }
  for (const auto& f : missing) {
    if (!std::filesystem::create_directory(f, error) || error) {
      const int code = error ? error.value() : EEXIST;
      throw InputError(fmt::format("cannot create the folder {}: {}; {}", f.string(),
                                   std::strerror(code), advice(code)));
    }
    created_.push_back(f);
    slots_.push_back(detail::remove_on_signal(f.string(), true));
  }
  if (!std::filesystem::is_directory(folder, error)) {
    throw InputError(fmt::format("cannot write into {}: it is not a folder", folder.string()));
  }
}

OutputFolder::~OutputFolder() {
  std::error_code ignored;
  for (auto f = created_.rbegin(); f != created_.rend(); ++f) std::filesystem::remove(*f, ignored);
  for (int slot : slots_) detail::forget(slot);
}

void OutputFolder::keep() {
  created_.clear();
  for (int slot : slots_) detail::forget(slot);
  slots_.clear();
}

}  // namespace critter
