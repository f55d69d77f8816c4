// The golden models: fixed histories learn to model.json texts whose hashes are pinned, for every
// thread count. A change of the learner that changes a model must change the pin on purpose (the
// failure prints the new hash); a change that should not (a refactoring, a faster kernel) is
// caught here bit for bit.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "critter/critter.hpp"

namespace critter {
namespace {

// 64-bit FNV-1a: the same on every machine and standard library, unlike std::hash.
std::uint64_t fnv1a(std::string_view text) {
  std::uint64_t hash = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

History wander(const std::string& world_name, std::size_t steps, std::uint64_t seed) {
  auto world = make_world(world_name);
  SimulateOptions o;
  o.steps = steps;
  o.seed = seed;
  return simulate(*world, o);
}

// Learns history on 1, 2, 3 and 8 threads; every text must hash to pinned.
void expect_golden(const History& history, std::uint64_t pinned) {
  std::string first;
  for (const std::size_t threads : {1u, 2u, 3u, 8u}) {
    LearnOptions o;
    o.threads = threads;
    const std::string text = model_json(learn(history, o));
    if (first.empty()) first = text;
    EXPECT_EQ(text, first) << "the model with threads = " << threads << " differs from threads = 1";
    EXPECT_EQ(fnv1a(text), pinned)
        << "with threads = " << threads << " the model hashes to 0x" << std::hex << fnv1a(text)
        << "; if the learner changed on purpose, pin that";
  }
}

TEST(Golden, TheCritterWorld) {
  expect_golden(wander("critter", 5000, 7), 0xc62ff5658cca280ULL);
}

constexpr std::uint64_t kEye = 0x20aa1e23f23f16f7ULL;

TEST(Golden, TheEye) {
  expect_golden(wander("eye", 5000, 3), kEye);
}

// Eigen sizes the blocks of a matrix product from the processor's caches; a processor with a
// 48 KB first-level cache gave another eye model until critter fixed the sizes. This test sets
// them as such a processor would, and puts them back after.
TEST(Golden, TheEyeWhereEigenFindsOtherCaches) {
  const std::ptrdiff_t l1 = Eigen::l1CacheSize(), l2 = Eigen::l2CacheSize(),
                       l3 = Eigen::l3CacheSize();
  Eigen::setCpuCacheSizes(std::ptrdiff_t{48} << 10, std::ptrdiff_t{2} << 20,
                          std::ptrdiff_t{256} << 20);
  expect_golden(wander("eye", 5000, 3), kEye);
  Eigen::setCpuCacheSizes(l1, l2, l3);
}

TEST(Golden, TheLaserFromPhysicalUnits) {
  // Ranges in world units, so the scaling of senses is part of the model.
  expect_golden(wander("laser", 4000, 2), 0xbfc58b50f12a7da8ULL);
}

}  // namespace
}  // namespace critter
