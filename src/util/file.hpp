// An open C stream that closes itself, also when the constructor of its owner throws after
// opening it (a reader that refuses a header must not keep the file open).
#pragma once

#include <cstdio>
#include <memory>

namespace critter::detail {

struct FileCloser {
  void operator()(std::FILE* file) const { std::fclose(file); }
};
using UniqueFile = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace critter::detail
