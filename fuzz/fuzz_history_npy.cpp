// The NPY history reader: senses.npy, actions.npy and names.json cut from the input (each part
// a 2-byte length, then its bytes).
#include <fuzzer/FuzzedDataProvider.h>

#include "critter/history.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace critter;
  FuzzedDataProvider input(data, size);
  const auto folder = fuzz::scratch() / "npy";
  std::filesystem::create_directories(folder);
  for (const char* name : {"senses.npy", "actions.npy", "names.json"}) {
    const std::string part = input.ConsumeRandomLengthString(1 << 16);
    if (part == "-") {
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
