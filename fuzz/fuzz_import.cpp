// The real-log importers: the first byte chooses DP-SLAM, CARMEN (and its pose source or its scan
// lines) or a table, the rest is the log, imported into memory.
#include "critter/import.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace critter;
  if (size == 0) return 0;
  const auto path = fuzz::scratch() / "log";
  fuzz::write(path, std::string_view(reinterpret_cast<const char*>(data) + 1, size - 1));
  fuzz::expect_only_input_errors([&] {
    CarmenImportOptions options;
    switch (data[0] % 5) {
      case 0:
        read_dpslam(path);
        break;
      case 1:
        read_carmen(path);
        break;
      case 2:
        options.pose = CarmenPose::odom;
        read_carmen(path, options);
        break;
      case 3:
        // The second raw laser by name (a RAWLASER2 line takes its pose from ODOM lines).
        options.scans = CarmenScans::rawlaser2;
        read_carmen(path, options);
        break;
      default:
        read_table(path);
        break;
    }
  });
  return 0;
}
