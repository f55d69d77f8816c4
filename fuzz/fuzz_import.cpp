// The real-log importers: the first byte chooses DP-SLAM or CARMEN (and its pose source), the
// rest is the log, imported into memory.
#include "critter/import.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace critter;
  if (size == 0) return 0;
  const auto path = fuzz::scratch() / "log";
  fuzz::write(path, std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  fuzz::expect_only_input_errors([&] {
    switch (data[0] % 3) {
      case 0:
        read_dpslam(path);
        break;
      case 1:
        read_carmen(path);
        break;
      default:
        read_carmen(path, CarmenImportOptions{CarmenPose::odom});
        break;
    }
  });
  return 0;
}
