// The CSV history reader: any bytes as a file, read to its end in chunks, with 1 and 2 parsing
// threads (the first error in file order either way).
#include "critter/history.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace critter;
  const auto path = fuzz::scratch() / "h.csv";
  fuzz::write(path, std::string_view(reinterpret_cast<const char*>(data), size));
  for (std::size_t threads : {1u, 2u}) {
    fuzz::expect_only_input_errors([&] {
      auto reader = open_history(path);
      reader->set_threads(threads);
      HistoryChunk chunk;
      while (reader->read(chunk, 37)) {
      }
    });
  }
  return 0;
}
