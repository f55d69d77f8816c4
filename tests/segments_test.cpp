// The canonical segment tree (learn/segments.hpp): any split of the segments into ranges, each
// built on its own and completed by one more tree, makes the very same merges as one process;
// the tree's statistics equal a naive whole-history accumulation up to rounding; packed states
// read back to the same bits.
#include "learn/segments.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
#include <string>

#include "critter/amvf.hpp"
#include "critter/sense_statistics.hpp"
#include "critter/simulate.hpp"
#include "critter/worlds.hpp"
#include "util/pack.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

// A state whose merge writes down its operands: two trees agree when their texts do.
struct Expression {
  std::string text;
  void merge(const Expression& next) { text = "(" + text + " " + next.text + ")"; }
};

void push_segments(std::size_t first, std::size_t last, detail::SegmentTree<Expression>& tree) {
  for (std::size_t k = first; k < last; ++k) tree.push(k, 1, {std::to_string(k)});
}

// The expression of segments [0, n) cut at the given points: each range builds its own nodes,
// and they are pushed in order into one more tree.
std::string split(std::size_t n, const std::vector<std::size_t>& cuts) {
  std::vector<std::size_t> ends = cuts;
  ends.push_back(n);
  detail::SegmentTree<Expression> complete;
  std::size_t first = 0;
  for (std::size_t end : ends) {
    detail::SegmentTree<Expression> range;
    push_segments(first, end, range);
    for (auto& node : range.nodes()) complete.push(node.first, node.count, std::move(node.state));
    first = end;
  }
  auto result = std::move(complete).result();
  return result ? result->text : "";
}

TEST(SegmentTree, EverySplitMakesTheSameMerges) {
  for (std::size_t n = 1; n <= 40; ++n) {
    const std::string one = split(n, {});
    // Pairwise: depth about log2(n), not n.
    EXPECT_LE(static_cast<std::size_t>(std::count(one.begin(), one.end(), '(')), n - 1);
    for (std::size_t a = 0; a <= n; ++a) {
      EXPECT_EQ(split(n, {a}), one) << n << " segments cut at " << a;
      for (std::size_t b = a; b <= n; b += 3) {
        EXPECT_EQ(split(n, {a, b}), one) << n << " segments cut at " << a << ", " << b;
      }
    }
  }
  EXPECT_EQ(split(5, {}), "(((0 1) (2 3)) 4)");
  // The roots [0, 4), [4, 6), [6, 7) merge from left to right.
  EXPECT_EQ(split(7, {}), "((((0 1) (2 3)) (4 5)) 6)");
}

// A state that notes whether it was settled.
struct Settled {
  std::size_t first = 0;
  bool settled = false;
  void merge(const Settled&) {}
  void settle() { settled = true; }
};

// Every node the tree keeps is settled, and a segment merged as soon as it is pushed is given
// back to on_merged unsettled (a pass reuses it for the next segment, storage and all).
TEST(SegmentTree, NodesKeptAreSettledAndSegmentsMergedAtOnceAreNot) {
  detail::SegmentTree<Settled> tree;
  std::vector<std::size_t> unsettled, settled;
  tree.on_merged([&](Settled& s) { (s.settled ? settled : unsettled).push_back(s.first); });
  for (std::size_t k = 0; k < 11; ++k) {
    tree.push(k, 1, {k});
    for (const auto& node : tree.nodes()) EXPECT_TRUE(node.state.settled) << "after " << k;
  }
  // Segments 1, 3, 5, 7, 9 merge into their left sibling as they come; 2 and 6 (into 0 and 4)
  // and then 4 (into 0) were kept for a while first.
  EXPECT_EQ(unsettled, (std::vector<std::size_t>{1, 3, 5, 7, 9}));
  EXPECT_EQ(settled, (std::vector<std::size_t>{2, 6, 4}));
}

TEST(SegmentTree, SegmentsAreWholeBlocksOfPassOne) {
  for (std::size_t width : {1u, 13u, 24u, 66u, 1026u, 5000u, 100000u}) {
    const std::size_t s = detail::segment_steps(width);
    EXPECT_EQ(s % SenseStatistics::kBlockSteps, 0u) << width;
    EXPECT_GE(s, 512u);
    EXPECT_LE(s, 4096u);
  }
  EXPECT_EQ(detail::segment_steps(1026), 4096u);  // the 32 x 32 eye
  EXPECT_EQ(detail::segment_steps(100000), 512u);
}

History wander(const std::string& world, std::size_t steps, std::size_t episodes = 1) {
  SimulateOptions o;
  o.steps = steps;
  o.seed = 4;
  o.episodes = episodes;
  return simulate(*make_world(world), o);
}

// The statistics of a history by segments of `steps`, combined in the tree.
SenseStatistics by_tree(const History& h, std::size_t steps) {
  const std::size_t ns = h.header.sense_count();
  detail::SegmentTree<SenseStatistics> tree;
  for (std::size_t first = 0, k = 0; first < h.steps; first += steps, ++k) {
    SenseStatistics s(ns, {}, 1);
    for (std::size_t t = first; t < std::min(h.steps, first + steps); ++t) {
      s.add(std::span(h.senses).subspan(t * ns, ns), h.episodes.empty() ? 0 : h.episodes[t]);
    }
    tree.push(k, 1, std::move(s));
  }
  return *std::move(tree).result();
}

TEST(SegmentTree, StatisticsEqualTheNaiveWholeUpToRounding) {
  // 3 episodes, and a last segment that is not full.
  const History h = wander("critter", 21000, 3);
  const std::size_t ns = h.header.sense_count();
  SenseStatistics naive(ns, {}, 1);
  for (std::size_t t = 0; t < h.steps; ++t) {
    naive.add(std::span(h.senses).subspan(t * ns, ns), h.episodes[t]);
  }
  const SenseStatistics tree = by_tree(h, detail::segment_steps(ns + h.header.action_count()));
  EXPECT_EQ(tree.steps(), naive.steps());
  EXPECT_EQ(tree.episodes(), 3u);
  for (std::size_t c = 0; c < ns; ++c) {
    EXPECT_EQ(tree.value_histogram(c), naive.value_histogram(c)) << c;
    EXPECT_EQ(tree.delta_histogram(c), naive.delta_histogram(c)) << c;
    EXPECT_EQ(tree.out_of_range(c), naive.out_of_range(c)) << c;
  }
  const auto a = tree.pair_sums(), b = naive.pair_sums();
  double largest = 0.0;
  std::size_t differ = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    largest = std::max(largest, std::abs(a[k] - b[k]) / std::max(1.0, std::abs(b[k])));
    differ += a[k] != b[k] ? 1 : 0;
  }
  EXPECT_LT(largest, 1e-13);
  // Not the same sums in another guise: the grouping does change some last bits.
  EXPECT_GT(differ, 0u);
}

TEST(SegmentTree, MotionFieldsEqualTheNaiveWholeUpToRounding) {
  const History h = wander("eye", 3000, 2);
  const std::size_t ns = h.header.sense_count(), na = h.header.action_count();
  Formation f;
  for (std::size_t c = 0; c < ns; ++c) f.sensors.push_back(c);
  const std::size_t side = static_cast<std::size_t>(std::lround(std::sqrt(double(ns))));
  for (std::size_t c = 0; c < ns; ++c) {
    f.positions.push_back({double(c % side), double(c / side)});
  }
  const std::vector<MotionDetectors> detectors{MotionDetectors(f, {})};
  AmvfAccumulator naive(detectors[0], na);
  HistoryChunk all;
  std::size_t offset = 0;
  auto read = [&](HistoryChunk& chunk, std::size_t max_steps) {
    const std::size_t n = std::min(max_steps, h.steps - offset);
    if (n == 0) return false;
    chunk = HistoryChunk{offset, n, ns, na, {}, {}, {}};
    chunk.senses.assign(h.senses.begin() + long(offset * ns),
                        h.senses.begin() + long((offset + n) * ns));
    chunk.actions.assign(h.actions.begin() + long(offset * na),
                         h.actions.begin() + long((offset + n) * na));
    chunk.episodes.assign(h.episodes.begin() + long(offset), h.episodes.begin() + long(offset + n));
    offset += n;
    naive.add(chunk);
    return true;
  };
  const auto tree = accumulate_amvf(detectors, ns, na, {}, read, 2);
  EXPECT_EQ(tree[0].transitions(), naive.transitions());
  EXPECT_EQ(tree[0].transitions(), h.steps - 2);  // one boundary
  ASSERT_EQ(tree[0].sums().size(), naive.sums().size());
  double largest = 0.0;
  for (const auto& [id, box] : naive.sums()) {
    const auto& other = tree[0].sums().at(id);
    EXPECT_EQ(other.count, box.count);
    for (std::size_t k = 0; k < box.sum.size(); ++k) {
      largest = std::max(largest,
                         std::abs(other.sum[k] - box.sum[k]) / std::max(1.0, std::abs(box.sum[k])));
    }
  }
  EXPECT_LT(largest, 1e-12);
}

TEST(SegmentTree, PackedStatisticsReadBackToTheSameBits) {
  const History h = wander("critter", 1700, 2);  // three full blocks and a part
  const std::size_t ns = h.header.sense_count();
  SenseStatistics s(ns, {}, 1);
  for (std::size_t t = 0; t < h.steps; ++t) {
    s.add(std::span(h.senses).subspan(t * ns, ns), h.episodes[t]);
  }
  std::vector<std::byte> bytes;
  s.pack(bytes);
  SenseStatistics back(ns, {}, 2);
  back.unpack(bytes);
  EXPECT_EQ(back.pair_sums(), s.pair_sums());
  EXPECT_EQ(back.steps(), s.steps());
  EXPECT_EQ(back.episodes(), s.episodes());
  for (std::size_t c = 0; c < ns; ++c) {
    EXPECT_EQ(back.delta_histogram(c), s.delta_histogram(c));
    EXPECT_EQ(back.minimum(c), s.minimum(c));
  }
  // Both go on alike.
  SenseStatistics more(ns, {}, 1);
  for (std::size_t t = 0; t < 300; ++t) more.add(std::span(h.senses).subspan(t * ns, ns), 1);
  s.merge(more);
  back.merge(more);
  EXPECT_EQ(back.pair_sums(), s.pair_sums());
  bytes.pop_back();
  EXPECT_THROW(back.unpack(bytes), std::runtime_error);
  SenseStatistics other(ns + 1, {}, 1);
  bytes.clear();
  s.pack(bytes);
  EXPECT_THROW(other.unpack(bytes), std::runtime_error);
}

TEST(SegmentTree, NestedStatesAreFramedAsBytesAndReadInPlace) {
  // put_nested writes what put(Bytes) writes, without a buffer of its own; get_view reads it
  // back as a view into the input, and refuses a frame longer than what is left.
  detail::Bytes nested, framed;
  const std::vector<double> values = {1.5, -2.0, 3.25};
  detail::Packer(nested).put_nested([&](detail::Bytes& into) { detail::Packer(into).put(values); });
  detail::Bytes inner;
  detail::Packer(inner).put(values);
  detail::Packer(framed).put(inner);
  EXPECT_EQ(nested, framed);
  detail::Unpacker u(nested);
  const auto view = u.get_view();
  EXPECT_TRUE(u.done());
  EXPECT_EQ(view.data(), nested.data() + sizeof(std::uint64_t));
  std::vector<double> back;
  detail::Unpacker(view).get(back);
  EXPECT_EQ(back, values);
  nested.pop_back();
  EXPECT_THROW(detail::Unpacker(nested).get_view(), std::runtime_error);
}

}  // namespace
}  // namespace critter
