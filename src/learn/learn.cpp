// The learner's pipeline: pass 1 with its scaling passes, the sensor structure (§4.2-4.4), pass 2
// and the action spaces (§4.5-4.7), over a history source (memory or a file).
#include "critter/learn.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <exception>
#include <functional>
#include <limits>
#include <optional>
#include <thread>

#include "actions/amvf_tree.hpp"
#include "critter/error.hpp"
#include "learn/normalization.hpp"
#include "learn/pass_two.hpp"
#include "learn/progress.hpp"
#include "learn/segments.hpp"
#include "learn/sources.hpp"
#include "learn/team.hpp"
#include "util/in_order.hpp"
#include "util/threads.hpp"

namespace critter {
namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// reader(chunk, max_steps), its seconds added to waited.
template <class Reader>
bool timed_read(Reader&& reader, HistoryChunk& chunk, std::size_t max_steps, double& waited) {
  const auto asked = std::chrono::steady_clock::now();
  const bool more = reader(chunk, max_steps);
  waited += seconds_since(asked);
  return more;
}

// Checks what the field tables cannot: options that must agree with each other.
void check_learn_options(const LearnOptions& options) {
  check_options(options);
  const auto& s = options.statistics;
  if (!(s.value_low < s.value_high)) {
    throw InputError(
        fmt::format("value_low must be below value_high, got [{}, {}]", s.value_low, s.value_high));
  }
  const auto& g = options.grouping;
  if (!(g.sweep_low < g.sweep_high)) {
    throw InputError(
        fmt::format("sweep_low must be below sweep_high, got [{}, {}]", g.sweep_low, g.sweep_high));
  }
}

// One pass over the steps of a source that begin at first_step (a multiple of the segment
// length), cut into segments of segment_steps(width) counted from the history's first step:
// each segment is accumulated from zero into make(header, threads) by add(state, chunk), then
// pushed into the segment tree (learn/segments.hpp), whose nodes are returned. A pass over few
// senses adds its segments on `threads` threads at once, each state on one (make's threads;
// detail::segments_side_by_side); over many, one segment after the other, each state sharing its
// blocks among the threads (states made with `threads`). Either way the tree holds the same states.
// The seconds it waited for the reader are added to waited.
template <class State>
struct Pass {
  HistoryHeader header;
  detail::SegmentTree<State> tree;
};

template <class State, class Make, class Add>
Pass<State> segmented_pass(detail::HistorySource& source, std::size_t first_step, const char* stage,
                           const Progress& progress, double& waited, std::size_t threads,
                           Make&& make, Add&& add, std::function<void(State&)> merged = {}) {
  detail::CallerProgress report(progress);
  const auto reader = source.open();
  Pass<State> pass{reader->header(), {}};
  pass.tree.on_merged(std::move(merged));
  const std::size_t steps =
      detail::segment_steps(pass.header.sense_count() + pass.header.action_count());
  threads = detail::thread_count(threads);
  const bool side_by_side = detail::segments_side_by_side(pass.header.sense_count(), threads);
  const std::size_t workers = side_by_side ? threads : 1;
  const std::size_t state_threads = side_by_side ? 1 : threads;
  struct Slot {
    std::vector<HistoryChunk> pieces;  // the segment's steps as the reader gave them
    std::size_t used = 0;              // pieces of this segment still to add
    std::size_t index = 0;             // the segment's
    std::optional<State> state;
  };
  std::size_t index = first_step / steps;
  bool ended = false;
  // A segment's pieces go back once added: a segment worked on before the one ahead of it is
  // done waits with its state alone.
  detail::Recycled<std::vector<HistoryChunk>> spare_pieces;
  const auto read = [&](HistoryChunk& into, std::size_t max) { return reader->read(into, max); };
  const auto fill = [&](Slot& slot) {
    if (slot.pieces.empty()) slot.pieces = spare_pieces.take();
    slot.used = 0;
    std::size_t filled = 0;
    while (!ended && filled < steps) {
      if (slot.used == slot.pieces.size()) slot.pieces.emplace_back();
      HistoryChunk& piece = slot.pieces[slot.used];
      if (!timed_read(read, piece, steps - filled, waited)) {
        ended = true;
        break;
      }
      if (filled == 0) slot.state.emplace(make(pass.header, state_threads));
      filled += piece.steps;
      // Side by side, the pieces wait for a worker; one segment after the other, each is added
      // as it comes, so that no more than a piece is held.
      if (side_by_side) {
        ++slot.used;
      } else {
        add(*slot.state, piece);
      }
      if (report) report(stage, reader->steps_read(), 0);
    }
    if (filled == 0) return false;
    slot.index = index++;
    return true;
  };
  const auto work = [&](Slot& slot) {
    for (std::size_t k = 0; k < slot.used; ++k) add(*slot.state, slot.pieces[k]);
    spare_pieces.give(std::move(slot.pieces));
    slot.pieces.clear();
  };
  const auto done = [&](Slot& slot) {
    pass.tree.push(slot.index, 1, std::move(*slot.state));
    slot.state.reset();
  };
  detail::in_order_on_workers<Slot>(workers, fill, work, done);
  report.end(stage, reader->steps_read(), 0);
  return pass;
}

// The state of the whole history from every rank's nodes, merged pairwise: at step 1, 2, 4, ...
// rank r, a multiple of twice the step, pushes the nodes of rank r + step into its tree, and rank
// r + step sends them and is done. Each receiver's nodes are those of a range that the sender's
// follows, so every push is the one rank 0 would make, and rank 0 ends with the very tree that one
// process builds; but it receives log2(K) ranks' nodes rather than K - 1, and the merges below it
// run on the other ranks at once. With everyone, every rank receives the result, else only rank
// 0 has it. make() gives an empty state to unpack into.
template <class State, class Make>
std::optional<State> combine(detail::Team& team, detail::SegmentTree<State> tree, bool everyone,
                             Make&& make) {
  if (team.size() == 1) return std::move(tree).result();
  const std::size_t rank = team.rank(), size = team.size();
  // A rank whose merge failed still takes part, so that no rank waits for ever; it tells the
  // rank it sends to, whose tree is then incomplete too, and agree() below throws its error.
  std::exception_ptr failed;
  bool incomplete = false;
  for (std::size_t step = 1; step < size; step *= 2) {
    if (rank % (2 * step) != 0) {
      detail::Bytes mine;
      detail::Packer p(mine);
      p.put(static_cast<std::uint8_t>(failed || incomplete ? 1 : 0));
      p.put(static_cast<std::uint64_t>(tree.nodes().size()));
      for (const auto& node : tree.nodes()) {
        p.put(static_cast<std::uint64_t>(node.first));
        p.put(static_cast<std::uint64_t>(node.count));
        p.put_nested([&](detail::Bytes& into) { node.state.pack(into); });
      }
      tree = detail::SegmentTree<State>();
      team.send(rank - step, mine);
      break;
    }
    if (rank + step >= size) continue;
    const detail::Bytes bytes = team.receive(rank + step);
    if (failed || incomplete) continue;
    try {
      detail::Unpacker u(bytes);
      if (u.get<std::uint8_t>() != 0) {
        incomplete = true;
        continue;
      }
      const auto nodes = u.get<std::uint64_t>();
      for (std::uint64_t k = 0; k < nodes; ++k) {
        const auto first = u.get<std::uint64_t>(), count = u.get<std::uint64_t>();
        State s = make();
        s.unpack(u.get_view());
        tree.push(first, count, std::move(s));
      }
    } catch (...) {
      failed = std::current_exception();  // thrown below, once every rank has sent
    }
  }
  std::optional<State> whole;
  detail::Bytes result;
  detail::agree(team, [&] {
    if (failed) std::rethrow_exception(failed);
    if (rank != 0) return;
    if (incomplete) throw std::logic_error("a rank's nodes were lost, but no rank failed");
    whole = std::move(tree).result();
    if (everyone && whole) whole->pack(result);
  });
  if (everyone) {
    team.broadcast(result);
    detail::agree(team, [&] {
      if (team.rank() == 0 || result.empty()) return;
      whole.emplace(make());
      whole->unpack(result);
    });
  }
  return whole;
}

// The states of the passes.
struct StatisticsState {
  SenseStatistics statistics;
  void merge(const StatisticsState& next) { statistics.merge(next.statistics); }
  void settle() { statistics.release_scratch(); }
  void pack(detail::Bytes& out) const { statistics.pack(out); }
  void unpack(std::span<const std::byte> in) { statistics.unpack(in); }
};

struct HistogramsState {
  detail::SenseHistograms histograms;
  void merge(const HistogramsState& next) { histograms.merge(next.histograms); }
  void pack(detail::Bytes& out) const { histograms.pack(out); }
  void unpack(std::span<const std::byte> in) { histograms.unpack(in); }
};

Model learn_groups(const HistoryHeader& header, const SenseStatistics& statistics,
                   const LearnOptions& options);
std::vector<Formation> learn_formations(const std::vector<double>& d1, std::size_t n,
                                        const Groups& groups, const LearnOptions& options,
                                        const detail::CandidateLayouts& make);
void add_sensoria(Model& model, std::vector<Formation> formations,
                  const SenseStatistics& statistics, const LearnOptions& options);

// A formation as bytes, every field, and back.
void pack_formation(detail::Packer& p, const Formation& f) {
  p.put(f.sensors);
  p.put(f.initial);
  p.put(f.positions);
  p.put(f.stress);
  p.put(static_cast<std::uint64_t>(f.iterations));
  p.put(static_cast<std::uint64_t>(f.neighbours));
  p.put(std::vector<char>(f.graph.begin(), f.graph.end()));
  p.put(static_cast<std::uint64_t>(f.kept_nearest));
}

void unpack_formation(detail::Unpacker& u, Formation& f) {
  u.get(f.sensors);
  u.get(f.initial);
  u.get(f.positions);
  u.get(f.stress);
  f.iterations = u.get<std::uint64_t>();
  f.neighbours = u.get<std::uint64_t>();
  const auto graph = u.get<std::vector<char>>();
  f.graph.assign(graph.begin(), graph.end());
  f.kept_nearest = u.get<std::uint64_t>();
}

// Formations' candidate layouts shared out among the ranks of a team: rank r lays out the
// candidates r, r + K, r + 2K, ... on its threads, and every rank receives all of them, so that
// every rank goes on to the same choice. A rank whose layouts failed makes every rank throw.
detail::CandidateLayouts layouts_of_team(detail::Team& team, std::size_t threads) {
  return [&team, threads](std::size_t count, const std::function<Formation(std::size_t)>& one) {
    const std::size_t k = team.size();
    std::vector<std::size_t> mine;
    for (std::size_t c = team.rank(); c < count; c += k) mine.push_back(c);
    std::string error;
    std::vector<Formation> done;
    try {
      done = detail::layouts_on_threads(threads)(mine.size(),
                                                 [&](std::size_t q) { return one(mine[q]); });
    } catch (const std::exception& e) {
      error = fmt::format("formation on rank {}: {}", team.rank(), e.what());
    }
    detail::Bytes bytes;
    {
      detail::Packer p(bytes);
      p.put(std::vector<char>(error.begin(), error.end()));
      p.put(static_cast<std::uint64_t>(done.size()));
      for (const Formation& f : done) pack_formation(p, f);
    }
    const detail::Gathered gathered = team.gather(bytes);
    detail::Bytes all;
    if (team.rank() == 0) {
      detail::Packer p(all);
      for (const auto& part : gathered.parts) {
        p.put_nested(
            [&](detail::Bytes& into) { into.insert(into.end(), part.begin(), part.end()); });
      }
    }
    team.broadcast(all);
    std::vector<Formation> trials(count);
    detail::Unpacker u(all);
    for (std::size_t from = 0; from < k; ++from) {
      detail::Unpacker part(u.get_view());
      const auto message = part.get<std::vector<char>>();
      if (!message.empty()) throw std::runtime_error(std::string(message.begin(), message.end()));
      const auto n = part.get<std::uint64_t>();
      for (std::uint64_t q = 0; q < n; ++q) unpack_formation(part, trials.at(from + q * k));
    }
    return trials;
  };
}

// learn_structure on a team: rank 0 finds the groups (it holds the statistics) and sends d1 and
// the groups to every rank; the ranks make the formations together (their candidate layouts
// shared out); rank 0 adds the motion levels. The model, on rank 0, is learn_structure's.
void learn_structure_together(const HistoryHeader& header,
                              std::optional<SenseStatistics>& statistics, std::size_t ns,
                              const LearnOptions& options, detail::Team& team, Model& model) {
  detail::Bytes inputs;
  detail::agree(team, [&] {
    if (team.rank() != 0) return;
    if (!statistics) statistics.emplace(ns, options.statistics, options.threads);
    model = learn_groups(header, *statistics, options);
    detail::Packer p(inputs);
    p.put(model.distances.d1);
    p.put(static_cast<std::uint64_t>(model.groups.size()));
    for (const auto& group : model.groups) p.put(group);
  });
  team.broadcast(inputs);
  const auto start = std::chrono::steady_clock::now();
  std::vector<double> d1;
  Groups groups;
  detail::agree(team, [&] {
    detail::Unpacker u(inputs);
    u.get(d1);
    groups.resize(u.get<std::uint64_t>());
    for (auto& group : groups) u.get(group);
  });
  // Every rank takes part in every layout's collectives (none throws before them: the inputs
  // are the same on every rank, and failures are sent).
  std::vector<Formation> formations =
      learn_formations(d1, ns, groups, options, layouts_of_team(team, options.threads));
  detail::agree(team, [&] {
    if (team.rank() != 0) return;
    add_sensoria(model, std::move(formations), *statistics, options);
    model.timings.stages.emplace_back("formation", seconds_since(start));
  });
}

// The first pass: every sensor's range, the action magnitudes and, while they may be the final
// ones, the statistics of the raw values.
struct FirstState {
  detail::SenseRanges ranges;
  ActionMagnitudes magnitudes;
  std::optional<SenseStatistics> statistics;
  void merge(const FirstState& next) {
    ranges.merge(next.ranges);
    magnitudes.merge(next.magnitudes);
    if (statistics && next.statistics) {
      statistics->merge(*next.statistics);
    } else {
      statistics.reset();
    }
  }
  void settle() {
    if (statistics) statistics->release_scratch();
  }
  void pack(detail::Bytes& out) const {
    detail::Packer p(out);
    p.put_nested([&](detail::Bytes& into) { ranges.pack(into); });
    p.put_nested([&](detail::Bytes& into) { magnitudes.pack(into); });
    p.put(static_cast<std::uint8_t>(statistics ? 1 : 0));
    p.put_nested([&](detail::Bytes& into) {
      if (statistics) statistics->pack(into);
    });
  }
  void unpack(std::span<const std::byte> in) {
    detail::Unpacker u(in);
    ranges.unpack(u.get_view());
    magnitudes.unpack(u.get_view());
    const auto has = u.get<std::uint8_t>();
    const auto part = u.get_view();
    if (has && !statistics) throw std::runtime_error("packed raw statistics with no room");
    if (has) {
      statistics->unpack(part);
    } else {
      statistics.reset();
    }
  }
};

// The scaling of every sense (docs/method.md, "Scaling senses"): its kind, then its sentinel and
// fences from the fine histograms (one more pass) when it is scaled robustly or its sentinels
// are to be missing. Every rank chooses the same from the same histograms. Its pass's wait for
// the history is added to waited.
std::vector<SenseScaling> choose_scaling(detail::HistorySource& source, const LearnOptions& options,
                                         const detail::SenseRanges& ranges,
                                         const Progress& progress, detail::Team& team,
                                         std::size_t first_step, double& waited) {
  const std::size_t ns = ranges.sense_count();
  ScalingKind kind = ScalingKind::none;
  if (options.normalize == Normalize::minmax) kind = ScalingKind::minmax;
  if (options.normalize == Normalize::automatic && ranges.outside_unit_range()) {
    kind = ScalingKind::robust;
  }
  std::vector<SenseScaling> scaling(ns);
  if (kind == ScalingKind::minmax) {
    for (std::size_t c = 0; c < ns; ++c) {
      scaling[c].kind = kind;
      scaling[c].low = ranges.low()[c];
      scaling[c].high = ranges.high()[c];
    }
  }
  if (kind != ScalingKind::robust && options.sentinel_mode != SentinelMode::missing) {
    return scaling;
  }
  const auto make = [&] { return HistogramsState{detail::SenseHistograms(ranges)}; };
  std::optional<Pass<HistogramsState>> pass;
  detail::agree(team, [&] {
    pass = segmented_pass<HistogramsState>(
        source, first_step, "sentinels", progress, waited, options.threads,
        [&](const HistoryHeader&, std::size_t) { return make(); },
        [](HistogramsState& s, const HistoryChunk& c) { s.histograms.add(c); });
  });
  std::optional<HistogramsState> histograms = combine(team, std::move(pass->tree), true, make);
  if (!histograms) histograms.emplace(make());
  std::vector<SenseScaling> found = detail::find_sentinels(histograms->histograms);
  if (kind == ScalingKind::robust) {
    return detail::robust_scaling(histograms->histograms, found, options.fence);
  }
  for (std::size_t c = 0; c < ns; ++c) {
    scaling[c].sentinel = found[c].sentinel;
    scaling[c].sentinel_edge = found[c].sentinel_edge;
    scaling[c].sentinel_share = found[c].sentinel_share;
  }
  return scaling;
}

// Pass 1 and the sensor structure. Pass 1 runs on the values as they are and finds every
// sensor's range; its statistics are kept while they may be the final ones (with auto, until a
// value lies outside [-1, 1]; never with minmax). When the senses are scaled, pass 1 is repeated
// on the scaled values, after the histogram pass that finds the sentinels and fences. On a team,
// every rank reads its own steps (from first_step) and rank 0 learns the structure; the other
// ranks receive it as model.json's text.
Model learn_structure_from(detail::HistorySource& source, const LearnOptions& options,
                           const Progress& progress, detail::Team& team, std::size_t first_step) {
  const auto start = std::chrono::steady_clock::now();
  double waited = 0.0;                            // for the history, over every pass
  std::atomic<std::size_t> statistics_steps = 0;  // steps added to statistics, over every pass
  const bool solo = team.size() == 1;
  bool raw_usable = options.normalize != Normalize::minmax;
  // Whether this rank still keeps raw statistics (it stops once its values leave [-1, 1]); the
  // segments of pass 1 may be added on several threads.
  std::atomic<bool> keep_raw = raw_usable;
  HistoryHeader header;
  std::optional<FirstState> first;
  std::size_t ns = 0, na = 0;
  // The statistics of a segment merged away, reset for the next segment.
  std::optional<SenseStatistics> spare;
  // (A spare's threads are those of the pass that made it.)
  const auto make_first = [&](std::size_t threads) {
    FirstState state{detail::SenseRanges(ns), ActionMagnitudes(na), std::nullopt};
    if (keep_raw && spare) {
      spare->reset();
      state.statistics = std::move(spare);
      spare.reset();
    } else if (keep_raw) {
      state.statistics.emplace(ns, options.statistics, threads);
    }
    return state;
  };
  std::optional<Pass<FirstState>> pass;
  detail::agree(team, [&] {
    pass = segmented_pass<FirstState>(
        source, first_step, raw_usable ? "pass 1" : "ranges", progress, waited, options.threads,
        [&](const HistoryHeader& h, std::size_t threads) {
          ns = h.sense_count();
          na = h.action_count();
          return make_first(threads);
        },
        [&](FirstState& s, const HistoryChunk& c) {
          s.ranges.add(c);
          s.magnitudes.add(c);
          // A segment's own values out of [-1, 1] put the whole history's out: its raw
          // statistics, and those of every segment made after, will not be used.
          if (keep_raw && options.normalize == Normalize::automatic &&
              s.ranges.outside_unit_range()) {
            keep_raw = false;
          }
          if (!keep_raw) s.statistics.reset();
          if (s.statistics) {
            s.statistics->add(c);
            statistics_steps += c.steps;
          }
        },
        [&](FirstState& merged) {
          if (merged.statistics && !spare) spare = std::move(merged.statistics);
        });
  });
  // Past the pass, states are made only to unpack other ranks' states into: the merges of the
  // combination below keep nothing for them.
  pass->tree.on_merged({});
  spare.reset();
  header = pass->header;
  ns = header.sense_count();
  na = header.action_count();
  // The states unpacked on rank 0 have room for statistics; a rank that stopped keeping them
  // sends states without, and merge keeps statistics only when both sides have them.
  keep_raw = raw_usable;
  first = combine(team, std::move(pass->tree), false, [&] { return make_first(options.threads); });
  // The ranges of the whole history on every rank.
  detail::SenseRanges ranges(ns);
  {
    detail::Bytes bytes;
    if (team.rank() == 0 && first) first->ranges.pack(bytes);
    if (!solo) team.broadcast(bytes);
    if (team.rank() == 0) {
      if (first) ranges = first->ranges;
    } else if (!bytes.empty()) {
      ranges.unpack(bytes);
    }
  }
  if (raw_usable && options.normalize == Normalize::automatic && ranges.outside_unit_range()) {
    raw_usable = false;
  }
  std::vector<SenseScaling> scaling =
      choose_scaling(source, options, ranges, progress, team, first_step, waited);
  std::optional<SenseStatistics> statistics;
  if (raw_usable && first && first->statistics) statistics = std::move(first->statistics);
  if (!raw_usable || detail::scaling_changes_values(scaling, options.sentinel_mode)) {
    statistics.reset();
    const auto make = [&](std::size_t threads) {
      return StatisticsState{SenseStatistics(ns, options.statistics, threads)};
    };
    std::optional<Pass<StatisticsState>> scaled;
    detail::agree(team, [&] {
      scaled = segmented_pass<StatisticsState>(
          source, first_step, "pass 1", progress, waited, options.threads,
          [&](const HistoryHeader&, std::size_t threads) { return make(threads); },
          [&](StatisticsState& s, HistoryChunk& c) {
            detail::apply_scaling(scaling, options.sentinel_mode, c);
            s.statistics.add(c);
            statistics_steps += c.steps;
          });
    });
    auto whole =
        combine(team, std::move(scaled->tree), false, [&] { return make(options.threads); });
    if (whole) statistics = std::move(whole->statistics);
  }
  const double pass_seconds = seconds_since(start);
  Model model;
  detail::Bytes structure;
  if (solo) {
    if (!statistics) statistics.emplace(ns, options.statistics, options.threads);
    model = learn_structure(header, *statistics, options);
  } else {
    learn_structure_together(header, statistics, ns, options, team, model);
  }
  detail::agree(team, [&] {
    if (team.rank() != 0) return;
    model.timings.stages.insert(model.timings.stages.begin(), {"pass 1", pass_seconds});
    model.timings.parts.insert(model.timings.parts.begin(),
                               {"pass 1", "waiting for the history", waited});
    model.timings.amounts.insert(
        model.timings.amounts.begin(),
        {{"pass 1", "pair-steps",
          static_cast<double>(statistics_steps) * static_cast<double>(ns) *
              static_cast<double>(ns > 0 ? ns - 1 : 0) / 2.0},
         {"pass 1", "steps of statistics", static_cast<double>(statistics_steps)}});
    model.normalization = scaling;
    // The boxes: as given, or the paper's 11 when the boxes do not span [-1, 1] (the robot's
    // actions fill part of them), or chosen from how the actions fill them.
    model.boxes_per_component = options.amvf.boxes_per_component;
    if (model.boxes_per_component == 0) model.boxes_per_component = kPaperBoxesPerComponent;
    if (first && options.amvf.box_range == BoxRange::automatic) {
      const auto cut = [](const std::vector<double>& extents) {
        return std::any_of(extents.begin(), extents.end(), [](double r) { return r != 1.0; });
      };
      auto box_ranges = first->magnitudes.box_ranges(model.boxes_per_component);
      if (options.amvf.boxes_per_component == 0 && !cut(box_ranges)) {
        model.boxes_per_component = first->magnitudes.boxes_per_component();
        box_ranges = first->magnitudes.box_ranges(model.boxes_per_component);
      }
      if (cut(box_ranges)) model.box_ranges = box_ranges;
    } else if (first && options.amvf.boxes_per_component == 0) {
      model.boxes_per_component = first->magnitudes.boxes_per_component();
    }
    if (!solo) {
      // What pass 2 needs that the other ranks lack: the formations and the box ranges (the
      // options and the scaling they have).
      detail::Packer p(structure);
      p.put(static_cast<std::uint64_t>(model.sensoria.size()));
      for (const auto& s : model.sensoria) {
        pack_formation(p, s.formation);
        p.put(static_cast<std::uint64_t>(s.motion_levels));
      }
      p.put(model.box_ranges);
      p.put(static_cast<std::uint64_t>(model.boxes_per_component));
      p.put(static_cast<std::uint64_t>(model.steps));
    }
  });
  if (!solo) {
    team.broadcast(structure);
    detail::agree(team, [&] {
      if (team.rank() == 0) return;
      model.header = header;
      model.header.episodes = false;
      model.options = options;
      model.normalization = scaling;
      detail::Unpacker u(structure);
      model.sensoria.resize(u.get<std::uint64_t>());
      for (auto& s : model.sensoria) {
        unpack_formation(u, s.formation);
        s.motion_levels = u.get<std::uint64_t>();
      }
      u.get(model.box_ranges);
      model.boxes_per_component = u.get<std::uint64_t>();
      model.steps = u.get<std::uint64_t>();
    });
  }
  return model;
}

// Pass 2 over the steps that begin at first_step, and on rank 0 the action spaces.
void learn_actions_from(Model& model, const std::function<bool(HistoryChunk&, std::size_t)>& read,
                        detail::Team& team, std::size_t first_step);

// Groups of the live senses (indices into `senses`) in the indices of all senses.
Groups in_senses(const Groups& groups, const std::vector<std::size_t>& senses) {
  Groups out;
  for (const auto& group : groups) {
    std::vector<std::size_t> members;
    for (std::size_t k : group) members.push_back(senses[k]);
    out.push_back(std::move(members));
  }
  return out;
}

// Pass 2 over a reader of the history, scaled as pass 1 was, telling progress.
void pass_two(Model& model, HistoryReader& history, const Progress& progress, detail::Team& team,
              std::size_t first_step) {
  const bool scaled =
      detail::scaling_changes_values(model.normalization, model.options.sentinel_mode);
  detail::CallerProgress report(progress);
  learn_actions_from(
      model,
      [&](HistoryChunk& chunk, std::size_t max_steps) {
        if (!history.read(chunk, max_steps)) return false;
        if (scaled) detail::apply_scaling(model.normalization, model.options.sentinel_mode, chunk);
        if (report) report("pass 2", history.steps_read(), model.steps);
        return true;
      },
      team, first_step);
  report.end("pass 2", history.steps_read(), model.steps);
}

Model learn_from(detail::HistorySource& source, const LearnOptions& options,
                 const Progress& progress, detail::Team& team = detail::solo_team(),
                 std::size_t first_step = 0) {
  detail::agree(team, [&] { check_learn_options(options); });
  Model model = learn_structure_from(source, options, progress, team, first_step);
  // What each pass read, for the ceilings of its reading (this rank's, as every amount).
  const auto read_by = [&](const char* stage, std::uint64_t steps, std::uint64_t bytes) {
    if (team.rank() != 0) return;
    if (steps > 0) {
      model.timings.amounts.emplace_back(stage, "steps from the history files",
                                         static_cast<double>(steps));
    }
    if (bytes > 0) {
      model.timings.amounts.emplace_back(stage, "bytes from the spill", static_cast<double>(bytes));
    }
  };
  const std::uint64_t steps = source.steps_from_files(), bytes = source.bytes_from_spill();
  read_by("pass 1", steps, bytes);
  std::unique_ptr<HistoryReader> reader;
  detail::agree(team, [&] { reader = source.open(); });
  pass_two(model, *reader, progress, team, first_step);
  read_by("pass 2", source.steps_from_files() - steps, source.bytes_from_spill() - bytes);
  return model;
}

}  // namespace

namespace {

// §4.2 the metrics and §4.3 the groups: the model without its sensoria.
Model learn_groups(const HistoryHeader& header, const SenseStatistics& statistics,
                   const LearnOptions& options) {
  Model model;
  model.header = header;
  model.header.episodes = false;  // a property of the history; the model counts them
  model.steps = statistics.steps();
  model.episodes = statistics.episodes();
  model.options = options;
  const std::size_t n = statistics.sense_count();
  for (std::size_t c = 0; c < n; ++c) model.out_of_range.push_back(statistics.out_of_range(c));

  model.normalization.assign(n, SenseScaling{});
  // Senses that never changed carry no information: they take no part in the grouping.
  std::vector<bool> live(n, true);
  std::vector<std::size_t> alive;  // the live senses, in order
  for (std::size_t c = 0; c < n; ++c) {
    live[c] = statistics.minimum(c) < statistics.maximum(c);
    (live[c] ? alive : model.dead).push_back(c);
  }

  // §4.2 the metrics, §4.3 the groups, among the live senses.
  auto start = std::chrono::steady_clock::now();
  model.distances = sensor_distances(
      statistics, options.metric, model.dead.empty() ? std::vector<bool>{} : live, options.threads);
  const std::size_t m = alive.size();
  std::vector<double> d(m * m);
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j = 0; j < m; ++j) d[i * m + j] = model.distances.d[alive[i] * n + alive[j]];
  }
  const auto& g = options.grouping;
  model.sweep = threshold_sweep(d, m, g.sweep_low, g.sweep_high);
  if (g.threshold) {
    model.threshold = *g.threshold;
    model.threshold_reason = "given";
  } else {
    const double diameter = d.empty() ? 0.0 : *std::max_element(d.begin(), d.end());
    const ThresholdChoice choice = choose_threshold(model.sweep, m, g.min_group, diameter);
    model.threshold = choice.threshold;
    model.threshold_reason = choice.reason;
  }
  // With no dead senses the live senses' indices are those of all senses.
  if (!model.dead.empty()) {
    for (auto& interval : model.sweep) interval.groups = in_senses(interval.groups, alive);
  }
  const Groups related = mcrt(d, m, model.threshold);
  model.mcrt.assign(n, {});
  for (std::size_t i = 0; i < m; ++i) {
    for (std::size_t j : related[i]) model.mcrt[alive[i]].push_back(alive[j]);
  }
  model.groups = in_senses(closure(related), alive);
  model.timings.stages.emplace_back("metrics and groups", seconds_since(start));

  return model;
}

std::vector<Formation> learn_formations(const std::vector<double>& d1, std::size_t n,
                                        const Groups& groups, const LearnOptions& options,
                                        const detail::CandidateLayouts& make) {
  std::vector<Formation> formations;
  for (const auto& group : groups) {
    if (group.size() < options.grouping.min_group) continue;
    formations.push_back(detail::formation(d1, n, group, options.formation, make, options.threads));
  }
  return formations;
}

void add_sensoria(Model& model, std::vector<Formation> formations,
                  const SenseStatistics& statistics, const LearnOptions& options) {
  for (Formation& formation : formations) {
    Sensorium sensorium;
    sensorium.formation = std::move(formation);
    sensorium.motion_levels = options.motion.levels > 0
                                  ? options.motion.levels
                                  : motion_levels(sensorium.formation, statistics);
    model.sensoria.push_back(std::move(sensorium));
  }
}

}  // namespace

Model learn_structure(const HistoryHeader& header, const SenseStatistics& statistics,
                      const LearnOptions& options) {
  Model model = learn_groups(header, statistics, options);
  // §4.4 a formation for every group big enough.
  const auto start = std::chrono::steady_clock::now();
  add_sensoria(model,
               learn_formations(model.distances.d1, statistics.sense_count(), model.groups, options,
                                detail::layouts_on_threads(options.threads)),
               statistics, options);
  model.timings.stages.emplace_back("formation", seconds_since(start));
  return model;
}

void learn_actions(Model& model, HistoryReader& history, const Progress& progress) {
  pass_two(model, history, progress, detail::solo_team(), 0);
}

namespace {

void learn_actions_from(Model& model, const std::function<bool(HistoryChunk&, std::size_t)>& read,
                        detail::Team& team, std::size_t first_step) {
  if (model.header.action_count() == 0 || model.sensoria.empty()) return;
  const std::vector<MotionDetectors> detectors = detail::pass_two_detectors(model);
  auto start = std::chrono::steady_clock::now();
  const std::size_t ns = model.header.sense_count(), na = model.header.action_count();
  const AmvfOptions amvf = detail::pass_two_amvf(model);
  const auto make = [&] { return detail::pass_two_parts(model, detectors); };
  std::optional<detail::SegmentTree<detail::AmvfParts>> tree;
  double waited = 0.0;
  std::size_t steps_read = 0;
  const auto timed = [&](HistoryChunk& chunk, std::size_t max_steps) {
    if (!timed_read(read, chunk, max_steps, waited)) return false;
    steps_read += chunk.steps;
    return true;
  };
  detail::agree(team, [&] {
    tree = detail::amvf_tree(detectors, ns, na, amvf, timed, model.options.threads,
                             model.box_ranges, first_step / detail::segment_steps(ns + na),
                             detail::segment_steps(ns + na));
  });
  std::optional<detail::AmvfParts> whole = combine(team, std::move(*tree), false, make);
  if (team.rank() != 0) return;
  if (!whole) whole.emplace(make());
  const auto& accumulators = whole->parts;
  model.timings.stages.emplace_back("pass 2", seconds_since(start));
  model.timings.parts.emplace_back("pass 2", "waiting for the history", waited);
  model.timings.amounts.emplace_back("pass 2", "steps", static_cast<double>(steps_read));
  start = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    Sensorium& s = model.sensoria[k];
    s.isolated_units = detectors[k].isolated();
    std::size_t filled = 0;
    for (const auto& [id, box] : accumulators[k].sums()) {
      filled += box.count >= model.options.action.min_count ? 1 : 0;
    }
    if (filled < 2) {
      // Not an error: the senses are learned, only the actions are too uniform to compare.
      s.action_note = fmt::format(
          "no action space: only {} action boxes have min_count = {} steps (the actions vary "
          "too little for {} boxes per component)",
          filled, model.options.action.min_count, model.boxes_per_component);
      continue;
    }
    s.action_space = action_space(accumulators[k], model.options.action);
  }
  model.timings.stages.emplace_back("action space", seconds_since(start));
}

}  // namespace

Model learn(const HistoryView& history, const LearnOptions& options, const Progress& progress) {
  const auto source = detail::memory_source(history);
  return learn_from(*source, options, progress);
}

Model learn(const History& history, const LearnOptions& options, const Progress& progress) {
  return learn(HistoryView(history), options, progress);
}

Model learn(const std::filesystem::path& history, const LearnOptions& options,
            const Progress& progress) {
  const auto source = detail::file_source({history}, options.spill, options.threads);
  return learn_from(*source, options, progress);
}

Model learn(std::span<const std::filesystem::path> histories, const LearnOptions& options,
            const Progress& progress) {
  const auto source =
      detail::file_source({histories.begin(), histories.end()}, options.spill, options.threads);
  return learn_from(*source, options, progress);
}

namespace detail {

Model learn_together(std::span<const std::filesystem::path> paths, const LearnOptions& options,
                     const Progress& progress, Team& team) {
  if (team.size() == 1) return learn(paths, options, progress);
  // Rank r takes the segments [n r / K, n (r + 1) / K) of the n the files hold (the last rank
  // reads to the end, whatever the estimate said).
  std::size_t first = 0, count = std::numeric_limits<std::size_t>::max();
  agree(team, [&] {
    if (paths.empty()) throw InputError("no history given");
    const HistoryHeader header = open_histories(paths)->header();
    const std::size_t steps = segment_steps(header.sense_count() + header.action_count());
    const std::size_t segments = (estimate_steps(paths) + steps - 1) / steps;
    const std::size_t r = team.rank(), k = team.size();
    first = segments * r / k * steps;
    if (r + 1 < k) count = segments * (r + 1) / k * steps - first;
  });
  const auto source =
      file_source_range({paths.begin(), paths.end()}, options.spill, options.threads, first, count);
  return learn_from(*source, options, progress, team, first);
}

}  // namespace detail

}  // namespace critter
