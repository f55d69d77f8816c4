#include "critter/diagnosis.hpp"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <optional>

#include "critter/error.hpp"
#include "learn/options_json.hpp"
#include "util/atomic_file.hpp"
#include "util/rng.hpp"

namespace critter {
namespace {

double median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<long>(mid), values.end());
  return values[mid];
}

// The near-returns of a run of distances d[1..] (d[0] = 0 is the start itself). A near-return
// is one dip: a run of steps below the threshold, timed at its lowest. A slow turn stays near
// its start for many steps, over which the senses' own steps make several local minima; each
// dip counts once. Neither the dip the run starts in nor one still open at its end counts.
StartDiagnosis analyse(const std::vector<double>& d, const DiagnosisOptions& o,
                       std::size_t min_returns) {
  StartDiagnosis out;
  out.median_distance = median(std::vector<double>(d.begin() + 1, d.end()));
  const double threshold = o.return_fraction * out.median_distance;
  std::size_t t = 1;
  while (t < d.size() && d[t] < threshold) ++t;
  while (t < d.size()) {
    if (!(d[t] < threshold)) {
      ++t;
      continue;
    }
    std::size_t lowest = t;
    for (; t < d.size() && d[t] < threshold; ++t) {
      if (d[t] <= d[lowest]) lowest = t;
    }
    if (t == d.size()) break;
    // The dip is V-shaped around its true time: the slope comes from the steeper side.
    double time = static_cast<double>(lowest);
    const double before = d[lowest - 1], after = d[lowest + 1], at = d[lowest];
    if (after <= before && before > at) {
      time += at / (before - at) < 0.5 ? at / (before - at) : 0.5;
    } else if (after > at) {
      time -= at / (after - at) < 0.5 ? at / (after - at) : 0.5;
    }
    out.returns.push_back(time);
  }
  if (out.returns.size() < min_returns) return out;
  std::vector<double> intervals;
  double previous = 0.0;
  for (double r : out.returns) {
    intervals.push_back(r - previous);
    previous = r;
  }
  const double typical = median(intervals);
  out.periodic = typical > 0.0 && std::all_of(intervals.begin(), intervals.end(), [&](double v) {
                   return std::abs(v - typical) <= o.cluster_tolerance * typical;
                 });
  if (out.periodic) out.period = out.returns.back() / static_cast<double>(out.returns.size());
  return out;
}

}  // namespace

ActionDiagnosis diagnose_action(World& world, std::span<const double> action,
                                const DiagnosisOptions& options, std::span<const double> travel) {
  if (action.size() != world.action_count()) {
    throw InputError(fmt::format("the action has {} components but world '{}' takes {}",
                                 action.size(), world.name(), world.action_count()));
  }
  if (options.starts == 0 || options.repeats < 2) {
    throw InputError("diagnosis needs at least 1 start and 2 repeats");
  }
  ActionDiagnosis out;
  out.action.assign(action.begin(), action.end());
  Rng seeds(options.seed, 11);
  std::vector<double> first(world.sense_count()), now(world.sense_count());
  for (std::size_t k = 0; k < options.starts; ++k) {
    world.reset(seeds.next());
    if (!travel.empty()) {
      for (std::size_t t = 0; t < options.travel_steps; ++t) world.act(travel);
    }
    world.sense(first);
    std::vector<double> d = {0.0};
    // A run continued past `repeats` is judged on all of it, and needs one return more: the
    // longer a run, the likelier two chance resemblances (a travel over a textured surface)
    // happen to fall at even intervals.
    const std::size_t most = std::max(options.repeats, options.max_repeats);
    StartDiagnosis start;
    std::size_t needed = options.min_returns;
    do {
      const std::size_t until = std::min(most, d.size() - 1 + options.repeats);
      while (d.size() - 1 < until) {
        world.act(action);
        world.sense(now);
        double sum = 0.0;
        for (std::size_t c = 0; c < now.size(); ++c) {
          sum += (now[c] - first[c]) * (now[c] - first[c]);
        }
        d.push_back(std::sqrt(sum));
      }
      if (d.size() - 1 > options.repeats) needed = options.min_returns + 1;
      start = analyse(d, options, needed);
    } while (start.returns.size() < needed && d.size() - 1 < most);
    out.starts.push_back(std::move(start));
  }
  std::vector<double> periods;
  for (const auto& s : out.starts) {
    if (s.periodic) periods.push_back(s.period);
  }
  out.periodic_starts = periods.size();
  // A start whose view repeats within the turn (a place that looks alike after half a turn)
  // returns at a whole fraction of the turn's period, and at the period too: its period, times
  // that whole number, is the turn's. The median period is the reference.
  if (!periods.empty()) {
    const double reference = median(periods);
    for (double& p : periods) {
      const double times = std::round(reference / p);
      if (times >= 2.0 && std::abs(times * p - reference) <= options.period_tolerance * reference) {
        p *= times;
      }
    }
  }
  if (!periods.empty()) {
    double mean = 0.0, spread = 0.0;
    for (double p : periods) mean += p / static_cast<double>(periods.size());
    for (double p : periods)
      spread += (p - mean) * (p - mean) / static_cast<double>(periods.size());
    out.period = mean;
    out.period_spread = std::sqrt(spread) / mean;
  }
  const double fraction =
      static_cast<double>(out.periodic_starts) / static_cast<double>(options.starts);
  if (fraction >= options.turn_fraction && out.period_spread <= options.period_tolerance) {
    out.verdict = Verdict::turn;
  } else if (fraction < options.travel_fraction) {
    out.verdict = Verdict::travel;
  } else {
    out.verdict = Verdict::neither;
  }
  return out;
}

Diagnosis diagnose(World& world, const Model& model, const DiagnosisOptions& options) {
  check_options(options);
  if (model.header.action_count() != world.action_count()) {
    throw InputError(
        fmt::format("the model has {} action components but world '{}' takes {}; "
                    "diagnose with the world the history came from",
                    model.header.action_count(), world.name(), world.action_count()));
  }
  Diagnosis out;
  out.world = world.name();
  out.options = options;
  // Every primitive from the reset starts.
  for (std::size_t s = 0; s < model.sensoria.size(); ++s) {
    const auto& space = model.sensoria[s].action_space;
    if (!space) continue;
    for (const Primitive& p : space->primitives) {
      out.primitives.push_back(
          {s, p.component, p.sign, diagnose_action(world, p.action, options), std::nullopt});
    }
  }
  // The turns again, from starts that a travel primitive reached.
  const auto travel = std::find_if(out.primitives.begin(), out.primitives.end(), [](const auto& p) {
    return p.result.verdict == Verdict::travel;
  });
  if (travel == out.primitives.end()) return out;
  out.travel = travel->result.action;
  for (PrimitiveDiagnosis& p : out.primitives) {
    if (p.result.verdict != Verdict::turn) continue;
    p.elsewhere = diagnose_action(world, p.result.action, options, out.travel);
    const bool same =
        p.elsewhere->verdict == Verdict::turn && std::abs(p.elsewhere->period - p.result.period) <=
                                                     options.period_tolerance * p.result.period;
    if (!same) p.result.verdict = Verdict::neither;
  }
  return out;
}

namespace {

nlohmann::json starts_json(const ActionDiagnosis& d) {
  nlohmann::json starts = nlohmann::json::array();
  for (const auto& start : d.starts) {
    starts.push_back({{"returns", start.returns},
                      {"median_distance", start.median_distance},
                      {"periodic", start.periodic},
                      {"period", start.period}});
  }
  return starts;
}

}  // namespace

std::string diagnosis_json(const Diagnosis& diagnosis) {
  nlohmann::json primitives = nlohmann::json::array();
  for (const PrimitiveDiagnosis& p : diagnosis.primitives) {
    const ActionDiagnosis& d = p.result;
    nlohmann::json item = {{"sensorium", p.sensorium},
                           {"component", p.component},
                           {"sign", p.sign},
                           {"action", d.action},
                           {"verdict", to_string(d.verdict)},
                           {"period", d.period},
                           {"period_spread", d.period_spread},
                           {"periodic_starts", d.periodic_starts},
                           {"starts", starts_json(d)}};
    if (p.elsewhere) {
      const ActionDiagnosis& e = *p.elsewhere;
      item["elsewhere"] = {
          {"travel", diagnosis.travel},       {"travel_steps", diagnosis.options.travel_steps},
          {"verdict", to_string(e.verdict)},  {"period", e.period},
          {"period_spread", e.period_spread}, {"periodic_starts", e.periodic_starts},
          {"starts", starts_json(e)}};
    }
    primitives.push_back(std::move(item));
  }
  // The parameters under their flag names, and "seed" as diagnosis.json has always had it.
  nlohmann::json parameters = detail::options_json(diagnosis.options);
  parameters["seed"] = diagnosis.options.seed;
  const nlohmann::json out = {{"format", "critter-diagnosis"},
                              {"version", 1},
                              {"world", diagnosis.world},
                              {"parameters", parameters},
                              {"primitives", primitives}};
  return out.dump(1) + "\n";
}

void save_diagnosis(const Diagnosis& diagnosis, const std::filesystem::path& file) {
  write_file_atomically(file, diagnosis_json(diagnosis));
}

std::vector<std::string> world_differences(const std::string& truth_json, const World& world) {
  const nlohmann::json truth = nlohmann::json::parse(truth_json, nullptr, false);
  const nlohmann::json here = nlohmann::json::parse(world.truth(), nullptr, false);
  std::vector<std::string> out;
  if (!truth.is_object() || !truth.contains("world") || !truth.contains("parameters")) return out;
  if (truth["world"] != world.name()) {
    out.push_back(fmt::format("world: {} in the history, {} here", truth["world"].dump(),
                              nlohmann::json(world.name()).dump()));
    return out;
  }
  if (!here.is_object() || !here.contains("parameters") || !truth["parameters"].is_object()) {
    return out;
  }
  const nlohmann::json& ours = here["parameters"];
  for (const auto& [key, value] : truth["parameters"].items()) {
    if (!ours.contains(key) || ours[key] == value) continue;
    out.push_back(
        fmt::format("{}: {} in the history, {} here", key, value.dump(), ours[key].dump()));
  }
  return out;
}

}  // namespace critter
