// Average motion vector fields, Pierce (1991), §4.6: pass 2 of the learner. The action space
// [-1, 1]^na is cut into boxes_per_component intervals per component (the paper: 11, centres
// +-10/11 = +-0.91, ..., 0), and every change s(t-1) -> s(t) of the history adds its motion
// field (MotionDetectors) to the box of the action a(t-1) that produced it. The amvf of a box is
// the mean of its fields.
//
// Like pass 1 this is a streaming, mergeable accumulator; merge() of the accumulators of
// consecutive parts equals the whole up to floating-point rounding (counts are exact). Boxes
// are stored sparsely, so any number of action components (1 to 6) works; only boxes that
// some step falls into take memory.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <span>
#include <vector>

#include "critter/history.hpp"
#include "critter/motion.hpp"
#include "critter/options.hpp"

namespace critter {

// What the boxes of each action component span. auto (the default): [-1, 1], unless fewer than
// 2% of the steps reach its last box on either side (|a| >= 1 - 2 / boxes_per_component), and the
// boxes then span [-r, r], r the 98th percentile of |a| (ActionMagnitudes): a robot that mostly
// drives forward with small turns, its motions scaled by their largest, fills the boxes of what
// it did instead of leaving its fastest turns in a handful of steps. full: always [-1, 1], the
// paper's.
enum class BoxRange { automatic, full };
template <>
inline constexpr std::array<std::string_view, 2> enum_names<BoxRange> = {"auto", "full"};

// The paper's boxes per action component (centres +-10/11, ..., 0).
inline constexpr std::size_t kPaperBoxesPerComponent = 11;

struct AmvfOptions {
  // Intervals per action component; 0 (the default) chooses in learn from pass 1
  // (ActionMagnitudes::boxes_per_component): the paper's 11, or 9 or 7 for a short history of
  // actions spread over the whole action space. An AmvfAccumulator made with 0 has 11.
  std::size_t boxes_per_component = 0;
  // What the boxes of each action component span (BoxRange).
  BoxRange box_range = BoxRange::automatic;
  friend bool operator==(const AmvfOptions&, const AmvfOptions&) = default;
};

template <class O, class Visit>
requires std::same_as<std::remove_const_t<O>, AmvfOptions>
void for_each_field(O& o, Visit&& visit) {
  visit(OptionField{"boxes_per_component",
                    "Action boxes per action component (the paper: 11); 0 chooses 11, 9 or 7 "
                    "from how many steps the boxes would get",
                    0, 1001},
        o.boxes_per_component);
  visit(OptionField{"box_range",
                    "What the action boxes span: auto (what the robot did, when fewer than 2% of "
                    "the steps reach the last box) or full ([-1, 1], the paper's)"},
        o.box_range);
}

// The boxes of the action space: along component k, per_component equal intervals of
// [-r_k, r_k] (r_k = ranges[k], 1 when ranges is empty: [-1, 1]); actions beyond belong to the
// end intervals. Box ids are in lexicographic order of their centres, component 0 varying
// slowest.
class ActionBoxes {
 public:
  // Throws InputError when per_component is 0, the box count exceeds 10^7, or a range is not
  // in (0, 1] or ranges has a size other than action_count (or 0).
  ActionBoxes(std::size_t action_count, std::size_t per_component, std::vector<double> ranges = {});
  std::size_t action_count() const { return action_count_; }
  std::size_t per_component() const { return per_component_; }
  // per_component^action_count.
  std::size_t count() const { return count_; }
  // r_k of every component.
  const std::vector<double>& ranges() const { return ranges_; }
  // The box holding an action (r_k belongs to the last interval).
  std::size_t box_of(std::span<const double> action) const;
  // The centre of a box: r_k (-1 + (2i + 1) / per_component) for interval i of component k.
  std::vector<double> center(std::size_t box) const;
  // The interval of each component that a box lies in.
  std::vector<std::size_t> intervals(std::size_t box) const;
  // The width of one interval of component k.
  double width(std::size_t k) const {
    return 2.0 * ranges_[k] / static_cast<double>(per_component_);
  }

 private:
  std::size_t action_count_;
  std::size_t per_component_;
  std::size_t count_;
  std::vector<double> ranges_;
};

// Here, to be inlined: pass 1 finds the boxes of three grids at every step, pass 2 one.
inline std::size_t ActionBoxes::box_of(std::span<const double> action) const {
  std::size_t box = 0;
  const auto n = static_cast<double>(per_component_);
  for (std::size_t k = 0; k < action_count_; ++k) {
    const double a = ranges_[k] == 1.0 ? action[k] : action[k] / ranges_[k];
    const double position = (a + 1.0) * 0.5 * n;
    std::size_t index = position <= 0.0 ? 0 : static_cast<std::size_t>(position);
    if (index >= per_component_) index = per_component_ - 1;
    box = box * per_component_ + index;
  }
  return box;
}

// The magnitudes of every action component over a history (the last step's action, which
// produced nothing, left out), in 4096 bins over [0, 1]: exact counts, mergeable, for the box
// ranges of AmvfOptions::box_range.
class ActionMagnitudes {
 public:
  static constexpr std::size_t kBins = 4096;
  explicit ActionMagnitudes(std::size_t action_count);
  // Adds the actions of a chunk, which follows the chunks added so far.
  void add(const HistoryChunk& chunk);
  // Adds the magnitudes of the steps that come right after this one's.
  void merge(const ActionMagnitudes& next);
  // The state as bytes and back (see SenseStatistics::pack).
  void pack(std::vector<std::byte>& out) const;
  void unpack(std::span<const std::byte> in);
  // The box range of every component for `per_component` boxes (AmvfOptions::box_range
  // "auto"): 1, or the upper edge of the bin holding the 98th percentile (nearest rank) of |a|
  // when fewer than 2% of the actions reach the last box.
  std::vector<double> box_ranges(std::size_t per_component) const;

  // The boxes per component that learn takes when AmvfOptions::boxes_per_component is 0. The
  // paper's 11, unless the actions are spread over the whole action space (at least 90% of the
  // 11^na boxes of [-1, 1]^na get a step) and its boxes would hold fewer than kStepsPerBox steps
  // (the median over the boxes that get one): then the finest of 9 and 7 whose boxes hold that
  // many, or 7. A robot that babbles over its whole action space gains signal over
  // noise from coarser boxes; the few boxes a robot fills that mostly drives forward stand for
  // the different actions it takes, and merging them would lose those (more in
  // docs/method.md, "Action boxes"). 11 also for more than 4 action components.
  std::size_t boxes_per_component() const;
  static constexpr std::uint64_t kStepsPerBox = 40;

 private:
  // Counts `rows` actions, one after the other from `actions`.
  void count(const double* actions, std::size_t rows);
  std::size_t action_count_;
  std::vector<std::uint64_t> bins_;  // action_count x kBins
  std::vector<double> pending_;      // the last action seen, counted when another follows
  // The steps of every box of [-1, 1]^na cut into 11, 9 and 7 (empty for more than 4 components).
  std::vector<ActionBoxes> grids_;
  std::vector<std::vector<std::uint64_t>> grid_counts_;
};

class AmvfAccumulator {
 public:
  struct Box {
    std::size_t count = 0;
    std::vector<double> sum;   // 2 * units values: sum of the motion fields
    double squared_norms = 0;  // sum of |field|^2, for the box's noise level
    // Per unit, the steps at which its motion was missing (NaN); empty when none was.
    std::vector<std::size_t> missing;
  };

  // detectors must outlive the accumulator. Throws InputError when boxes_per_component is 0 or
  // the box count exceeds 10^7. box_ranges: ActionBoxes' ranges (empty: [-1, 1]).
  AmvfAccumulator(const MotionDetectors& detectors, std::size_t action_count,
                  AmvfOptions options = {}, std::vector<double> box_ranges = {});

  // Adds one step of the history (all senses, the action taken after them, its episode label),
  // in order. The change from the step before is credited only when that step has the same
  // label: across episodes the action did not produce the change.
  void add(std::span<const double> senses, std::span<const double> action,
           std::int64_t episode = 0);
  void add(const HistoryChunk& chunk);
  // Adds the accumulator of the steps right after this one's.
  void merge(const AmvfAccumulator& next);
  // The sums as bytes and back (see SenseStatistics::pack), into an accumulator made with the
  // same detectors, action count, options and box ranges.
  void pack(std::vector<std::byte>& out) const;
  void unpack(std::span<const std::byte> in);

  const ActionBoxes& boxes() const { return boxes_; }
  const std::map<std::size_t, Box>& sums() const { return sums_; }
  std::size_t units() const { return detectors_->size(); }
  // Changes credited so far (steps - 1 in one episode; one fewer for each boundary).
  std::size_t transitions() const { return transitions_; }
  // The amvf of a box: its mean field, zeros for an empty box. A unit whose motion was missing at
  // some steps (MotionDetectors) has the mean over the others.
  std::vector<double> mean_field(std::size_t box) const;

 private:
  void credit(std::span<const double> previous, std::span<const double> action,
              std::span<const double> current);

  const MotionDetectors* detectors_;
  ActionBoxes boxes_;
  std::map<std::size_t, Box> sums_;
  std::size_t transitions_ = 0;
  std::vector<double> first_senses_;
  std::vector<double> last_senses_;
  std::vector<double> last_action_;
  std::int64_t first_episode_ = 0;
  std::int64_t last_episode_ = 0;
  std::vector<double> scratch_;
};

// Pass 2 over a whole history of sense_count senses, one accumulator per set of detectors.
// read(chunk, max_steps) replaces chunk with the next steps, at most max_steps of them, and returns
// false at the end, as HistoryReader::read does; it is called on any of the threads, one call at a
// time, in the order of the steps. The history is cut into
// segments whose length depends only on its width; each segment is credited by accumulators of
// its own, `threads` segments at once (0: as many as cores), and they are merged in one canonical
// tree of the segment indices (pairwise; docs/commands.md, "The order of the sums"), so the
// result is the same for any thread count and any split among processes. box_ranges: what the boxes
// of each action component span (ActionBoxes; empty: [-1, 1]). Throws InputError when a chunk's
// width differs from the detectors'.
std::vector<AmvfAccumulator> accumulate_amvf(
    std::span<const MotionDetectors> detectors, std::size_t sense_count, std::size_t action_count,
    const AmvfOptions& options, const std::function<bool(HistoryChunk&, std::size_t)>& read,
    std::size_t threads = 0, const std::vector<double>& box_ranges = {});

}  // namespace critter
