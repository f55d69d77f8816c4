// The NPY history reader: senses.npy, actions.npy, names.json and episodes.npy cut from the input
// (each part bytes up to a lone backslash, see FuzzedDataProvider; "-" leaves a part out, as
// does an empty episodes.npy).
#include <fuzzer/FuzzedDataProvider.h>

#include "critter/history.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace critter;
  FuzzedDataProvider input(data, size);
  const auto folder = fuzz::scratch() / "npy";
  std::filesystem::create_directories(folder);
  for (const char* name : {"senses.npy", "actions.npy", "names.json", "episodes.npy"}) {
    const std::string part = input.ConsumeRandomLengthString(1 << 16);
    const bool labels = std::string_view(name) == "episodes.npy";
    if (part == "-" || (labels && part.empty())) {
      std::filesystem::remove(folder / name);  // a part left out
    } else {
      fuzz::write(folder / name, part);
    }
  }
  fuzz::expect_only_input_errors([&] {
    auto reader = open_history(folder);
    HistoryChunk chunk;
    while (reader->read(chunk, 17)) {
    }
  });
  return 0;
}
