// Output files that appear whole (util/atomic_file.hpp), and what SIGINT and SIGTERM leave
// (util/cleanup.hpp): a file is linked as its target where there is none and replaces one that
// is there, and a signal that comes while signals are held waits until they are released.
#include "util/cleanup.hpp"

#include <gtest/gtest.h>

#include <csignal>
#include <filesystem>
#include <string>

#include "test_util.hpp"
#include "util/atomic_file.hpp"

namespace critter {
namespace {

using test::TempDir;

std::size_t entries(const std::filesystem::path& folder) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(folder)) ++n;
  return n;
}

TEST(AtomicFile, AppearsOnlyOnCommitAndReplacesWhatWasThere) {
  TempDir dir;
  {
    AtomicFile file(dir / "a.txt");
    file.write("first");
    file.flush();
    // Written out, but not in place: nothing in the folder yet.
    EXPECT_EQ(entries(dir.path()), 0u);
    file.commit();
  }
  EXPECT_EQ(test::read_file(dir / "a.txt"), "first");
  {
    AtomicFile file(dir / "a.txt");
    file.write("second, longer");
    file.commit();
  }
  EXPECT_EQ(test::read_file(dir / "a.txt"), "second, longer");
  // A file dropped before commit leaves the one there as it was, and nothing beside it.
  {
    AtomicFile file(dir / "a.txt");
    file.write("dropped");
  }
  EXPECT_EQ(test::read_file(dir / "a.txt"), "second, longer");
  EXPECT_EQ(entries(dir.path()), 1u);
}

// In a child process with the command line's handlers: a file registered for removal, a SIGTERM
// raised while signals are held. The child goes on (it writes `survived`), and ends by the
// signal once they are released, the registered file removed.
TEST(SignalsHeld, ASignalWaitsUntilTheyAreReleased) {
  TempDir dir;
  const std::string doomed = (dir / "doomed.partial").string();
  const std::string survived = (dir / "survived").string();
  EXPECT_EXIT(
      {
        detail::install_signal_cleanup();
        test::write_file(doomed, "x");
        detail::remove_on_signal(doomed, false);
        {
          const detail::SignalsHeld held;
          std::raise(SIGTERM);
          test::write_file(survived, "yes");
        }
        test::write_file(dir / "after", "no");
        std::exit(0);
      },
      ::testing::KilledBySignal(SIGTERM), "");
  EXPECT_TRUE(std::filesystem::exists(survived));
  EXPECT_FALSE(std::filesystem::exists(doomed));
  EXPECT_FALSE(std::filesystem::exists(dir / "after"));
}

}  // namespace
}  // namespace critter
