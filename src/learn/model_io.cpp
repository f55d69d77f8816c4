// model.json written and read back, and the folder of a saved model.
#include "critter/model_io.hpp"

#include <fmt/format.h>

#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "critter/error.hpp"
#include "critter/motion.hpp"
#include "learn/options_json.hpp"
#include "report/figures.hpp"
#include "util/atomic_file.hpp"
#include "util/json_value.hpp"

namespace critter {
namespace {

using nlohmann::json;

// The model.json versions this critter reads.
constexpr int kVersion = 1;

// A value that a model.json may leave out (a hand-written model holding only the primitives to
// diagnose); one that is there must have the right type.
template <class T>
T get_or(const json& j, const char* key, T fallback) {
  return detail::json_value_or<T>(j, key, std::move(fallback));
}

json matrix_json(const std::vector<double>& m, std::size_t n) {
  json rows = json::array();
  for (std::size_t i = 0; i < n; ++i) {
    rows.push_back(std::vector<double>(m.begin() + static_cast<long>(i * n),
                                       m.begin() + static_cast<long>((i + 1) * n)));
  }
  return rows;
}

std::vector<double> matrix_from(const json& rows, std::size_t n) {
  std::vector<double> m;
  if (rows.size() != n)
    throw InputError(fmt::format("a distance matrix has {} rows, not {}", rows.size(), n));
  for (const auto& row : rows) {
    const auto values = row.get<std::vector<double>>();
    if (values.size() != n) {
      throw InputError(
          fmt::format("a distance matrix row has {} values, not {}", values.size(), n));
    }
    m.insert(m.end(), values.begin(), values.end());
  }
  return m;
}

json points_json(const std::vector<Point>& points) {
  json out = json::array();
  for (const Point& p : points) out.push_back({p[0], p[1]});
  return out;
}

std::vector<Point> points_from(const json& points) {
  std::vector<Point> out;
  for (const auto& p : points) {
    const auto xy = p.get<std::vector<double>>();
    if (xy.size() != 2) throw InputError("a position must have 2 coordinates");
    out.push_back({xy[0], xy[1]});
  }
  return out;
}

json action_space_json(const ActionSpace& space) {
  json amvf = json::array();
  for (const auto& b : space.amvf) {
    amvf.push_back({{"box", b.box},
                    {"center", b.center},
                    {"count", b.count},
                    {"field", b.field},
                    {"used", b.used},
                    {"standard_error", b.standard_error},
                    {"coefficients", b.coefficients},
                    {"explained", b.explained}});
  }
  json components = json::array();
  for (const auto& c : space.components) {
    components.push_back({{"singular_value", c.singular_value},
                          {"variance_fraction", c.variance_fraction},
                          {"field", c.field}});
  }
  json primitives = json::array();
  for (const auto& p : space.primitives) {
    primitives.push_back({{"component", p.component},
                          {"box", p.box},
                          {"action", p.action},
                          {"sign", p.sign},
                          {"cosine", p.cosine},
                          {"share", p.share},
                          {"strength", p.strength}});
  }
  return {{"boxes_per_component", space.boxes_per_component},
          {"box_range", space.box_ranges},
          {"amvf", amvf},
          {"mean_field", space.mean_field},
          {"components", components},
          {"primitives", primitives},
          {"noise_singular_value", space.noise_singular_value},
          {"significant_components", space.significant},
          {"rotated_components", space.rotated},
          {"dof", space.dof}};
}

ActionSpace action_space_from(const json& j, std::size_t action_count) {
  ActionSpace space;
  space.boxes_per_component = get_or<std::size_t>(j, "boxes_per_component", 11);
  space.box_ranges = get_or<std::vector<double>>(j, "box_range", {});
  const ActionBoxes boxes(action_count, space.boxes_per_component, space.box_ranges);
  for (const auto& b : get_or<json>(j, "amvf", json::array())) {
    BoxField box;
    box.center = b.at("center").get<std::vector<double>>();
    if (box.center.size() != action_count) {
      throw InputError(fmt::format("an amvf box centre has {} components, not {}",
                                   box.center.size(), action_count));
    }
    // Version 1 as first written has no box ids: they follow from the centres.
    box.box = b.contains("box") ? detail::json_value<std::size_t>(b["box"], "box")
                                : boxes.box_of(box.center);
    box.count = get_or<std::size_t>(b, "count", 0);
    box.field = get_or<std::vector<double>>(b, "field", {});
    box.used = get_or<bool>(b, "used", false);
    box.standard_error = get_or<double>(b, "standard_error", 0.0);
    box.coefficients = get_or<std::vector<double>>(b, "coefficients", {});
    box.explained = get_or<double>(b, "explained", 0.0);
    space.amvf.push_back(std::move(box));
  }
  space.mean_field = get_or<std::vector<double>>(j, "mean_field", {});
  for (const auto& c : get_or<json>(j, "components", json::array())) {
    space.components.push_back({get_or<double>(c, "singular_value", 0.0),
                                get_or<double>(c, "variance_fraction", 0.0),
                                get_or<std::vector<double>>(c, "field", {})});
  }
  for (const auto& p : get_or<json>(j, "primitives", json::array())) {
    Primitive primitive;
    primitive.component = detail::json_value<std::size_t>(p.at("component"), "component");
    primitive.action = p.at("action").get<std::vector<double>>();
    if (primitive.action.size() != action_count) {
      throw InputError(fmt::format("a primitive has {} action components, not {}",
                                   primitive.action.size(), action_count));
    }
    primitive.box = p.contains("box") ? detail::json_value<std::size_t>(p["box"], "box")
                                      : boxes.box_of(primitive.action);
    primitive.sign = get_or<int>(p, "sign", 1);
    primitive.cosine = get_or<double>(p, "cosine", 0.0);
    primitive.share = get_or<double>(p, "share", 0.0);
    primitive.strength = get_or<double>(p, "strength", 0.0);
    space.primitives.push_back(std::move(primitive));
  }
  space.noise_singular_value = get_or<double>(j, "noise_singular_value", 0.0);
  space.significant = get_or<std::size_t>(j, "significant_components", 0);
  space.rotated =
      get_or<std::vector<std::pair<std::size_t, std::size_t>>>(j, "rotated_components", {});
  space.dof = get_or<std::size_t>(j, "dof", 0);
  return space;
}

// One record per sense: how it was scaled, and its sentinel (null when it has none).
json normalization_json(const std::vector<SenseScaling>& normalization) {
  json out = json::array();
  for (const SenseScaling& s : normalization) {
    json record = {{"kind", std::string(to_string(s.kind))},
                   {"low", s.low},
                   {"high", s.high},
                   {"sentinel", nullptr},
                   {"sentinel_share", s.sentinel_share}};
    if (s.sentinel) {
      record["sentinel"] = *s.sentinel;
      record["sentinel_edge"] = s.sentinel_edge;
    }
    out.push_back(std::move(record));
  }
  return out;
}

// The records of "normalization": an array of them, or as version 1 first wrote it, an object
// {"method": "none"} or {"method": "minmax", "low": [...], "high": [...]}. A model without it
// had its senses as they were.
std::vector<SenseScaling> normalization_from(const json& j, std::size_t n) {
  std::vector<SenseScaling> out(n);
  if (j.is_null()) return out;
  if (j.is_object()) {
    const std::string method = j.value("method", "none");
    if (method == "none") return out;
    if (method != "minmax") {
      throw InputError(
          fmt::format("normalization method '{}' is not one of: none, minmax", method));
    }
    const auto low = j.at("low").get<std::vector<double>>();
    const auto high = j.at("high").get<std::vector<double>>();
    if (low.size() != n || high.size() != n) {
      throw InputError("the normalization has not one range per sense");
    }
    for (std::size_t c = 0; c < n; ++c) {
      out[c].kind = ScalingKind::minmax;
      out[c].low = low[c];
      out[c].high = high[c];
    }
    return out;
  }
  if (!j.is_array() || j.size() != n) {
    throw InputError(fmt::format("the normalization must hold one record per sense ({}), got {}", n,
                                 j.dump().substr(0, 80)));
  }
  for (std::size_t c = 0; c < n; ++c) {
    const json& r = j[c];
    SenseScaling& s = out[c];
    s.kind = parse_enum<ScalingKind>(get_or<std::string>(r, "kind", "none"), "normalization kind");
    s.low = get_or<double>(r, "low", -1.0);
    s.high = get_or<double>(r, "high", 1.0);
    if (r.contains("sentinel") && !r["sentinel"].is_null()) {
      s.sentinel = r["sentinel"].get<double>();
      s.sentinel_edge = get_or<double>(r, "sentinel_edge", *s.sentinel);
    }
    s.sentinel_share = get_or<double>(r, "sentinel_share", 0.0);
  }
  return out;
}

json model_to_json(const Model& model) {
  const std::size_t n = model.distances.n;
  json sweep = json::array();
  for (const auto& s : model.sweep) {
    sweep.push_back({{"from", s.from}, {"to", s.to}, {"groups", s.groups}, {"largest", s.largest}});
  }
  json sensoria = json::array();
  for (const auto& s : model.sensoria) {
    const Formation& f = s.formation;
    sensoria.push_back({{"sensors", f.sensors},
                        {"positions", points_json(f.positions)},
                        {"stress", f.stress},
                        {"initial_positions", points_json(f.initial)},
                        {"neighbours", f.neighbours},
                        {"neighbours_chosen_by", f.graph},
                        {"kept_nearest", f.kept_nearest},
                        {"iterations", f.iterations},
                        {"isolated_units", s.isolated_units},
                        {"motion_levels", s.motion_levels}});
    if (s.action_space) sensoria.back()["action_space"] = action_space_json(*s.action_space);
    if (!s.action_note.empty()) sensoria.back()["action_space_note"] = s.action_note;
  }
  return {{"format", "critter-model"},
          {"version", kVersion},
          {"senses", model.header.senses},
          {"actions", model.header.actions},
          {"steps", model.steps},
          {"episodes", model.episodes},
          {"parameters", detail::options_json(model.options)},
          {"distance",
           {{"d1", matrix_json(model.distances.d1, n)},
            {"d2", matrix_json(model.distances.d2, n)},
            {"d3", matrix_json(model.distances.d3, n)},
            {"d", matrix_json(model.distances.d, n)}}},
          {"threshold", {{"used", model.threshold}, {"reason", model.threshold_reason}}},
          {"threshold_sweep", sweep},
          {"mcrt", model.mcrt},
          {"groups", model.groups},
          {"sensoria", sensoria},
          {"out_of_range", model.out_of_range},
          {"dead", model.dead},
          {"box_range", model.box_ranges},
          {"normalization", normalization_json(model.normalization)}};
}

Model model_from_json(const json& j, const std::string& where) {
  if (!j.is_object() || !j.contains("format") || j["format"] != "critter-model") {
    throw InputError(fmt::format(
        "{} is not a critter model: it has no \"format\": \"critter-model\" (write one with "
        "critter learn)",
        where));
  }
  // A model without a version was written by hand, in the form of version 1.
  const json version = j.value("version", json(kVersion));
  if (!version.is_number_integer() || version != kVersion) {
    throw InputError(fmt::format(
        "{}: model version {} is not one this critter reads ({}); learn the history again with "
        "this critter, or read the model with the critter that wrote it",
        where, version.dump(), kVersion));
  }
  Model model;
  model.header.senses = get_or<std::vector<std::string>>(j, "senses", {});
  model.header.actions = get_or<std::vector<std::string>>(j, "actions", {});
  if (!model.header.senses.empty()) check_header(model.header, where);
  const std::size_t n = model.header.sense_count();
  model.steps = get_or<std::size_t>(j, "steps", 0);
  model.episodes = get_or<std::size_t>(j, "episodes", 1);
  if (j.contains("parameters")) detail::options_from_json(j["parameters"], where, model.options);
  if (j.contains("distance")) {
    const auto& d = j["distance"];
    model.distances.n = n;
    model.distances.d1 = matrix_from(d.at("d1"), n);
    model.distances.d2 = matrix_from(d.at("d2"), n);
    model.distances.d3 = matrix_from(d.at("d3"), n);
    model.distances.d = matrix_from(d.at("d"), n);
  }
  if (j.contains("threshold")) {
    model.threshold = j["threshold"].at("used").get<double>();
    model.threshold_reason = j["threshold"].at("reason").get<std::string>();
  }
  for (const auto& s : get_or<json>(j, "threshold_sweep", json::array())) {
    model.sweep.push_back({s.at("from").get<double>(), s.at("to").get<double>(),
                           detail::json_value<Groups>(s.at("groups"), "groups"),
                           detail::json_value<std::size_t>(s.at("largest"), "largest")});
  }
  model.mcrt = get_or<Groups>(j, "mcrt", {});
  model.groups = get_or<Groups>(j, "groups", {});
  for (const auto& group : model.groups) {
    for (std::size_t s : group) {
      if (s >= n) throw InputError(fmt::format("group member {} is not a sense index", s));
    }
  }
  for (const auto& s : get_or<json>(j, "sensoria", json::array())) {
    Sensorium sensorium;
    Formation& f = sensorium.formation;
    f.sensors = get_or<std::vector<std::size_t>>(s, "sensors", {});
    for (std::size_t k : f.sensors) {
      if (k >= n) throw InputError(fmt::format("sensorium member {} is not a sense index", k));
    }
    f.positions = points_from(get_or<json>(s, "positions", json::array()));
    f.initial = points_from(get_or<json>(s, "initial_positions", json::array()));
    if (f.positions.size() != f.sensors.size() || f.initial.size() != f.sensors.size()) {
      throw InputError("a sensorium has not one position per sensor");
    }
    f.stress = get_or<double>(s, "stress", 0.0);
    f.neighbours = get_or<std::size_t>(s, "neighbours", 0);
    f.graph = get_or<std::string>(s, "neighbours_chosen_by", "");
    f.kept_nearest = get_or<std::size_t>(s, "kept_nearest", 0);
    f.iterations = get_or<std::size_t>(s, "iterations", 0);
    sensorium.isolated_units = get_or<std::size_t>(s, "isolated_units", 0);
    // Models from before the levels had the paper's detectors alone.
    sensorium.motion_levels = get_or<std::size_t>(s, "motion_levels", 1);
    if (sensorium.motion_levels < 1 || sensorium.motion_levels > MotionDetectors::kMaxLevels) {
      throw InputError(fmt::format("\"motion_levels\" must be from 1 to {}, not {}",
                                   MotionDetectors::kMaxLevels, sensorium.motion_levels));
    }
    if (s.contains("action_space")) {
      sensorium.action_space = action_space_from(s["action_space"], model.header.action_count());
    }
    sensorium.action_note = get_or<std::string>(s, "action_space_note", "");
    model.sensoria.push_back(std::move(sensorium));
  }
  model.out_of_range = get_or<std::vector<std::uint64_t>>(j, "out_of_range", {});
  model.dead = get_or<std::vector<std::size_t>>(j, "dead", {});
  for (std::size_t s : model.dead) {
    if (s >= n) throw InputError(fmt::format("dead sense {} is not a sense index", s));
  }
  model.normalization = normalization_from(get_or<json>(j, "normalization", json()), n);
  model.box_ranges = get_or<std::vector<double>>(j, "box_range", {});
  if (!model.box_ranges.empty()) {
    // ActionBoxes checks the ranges: their number and that each lies in (0, 1].
    ActionBoxes(model.header.action_count(), 1, model.box_ranges);
  }
  return model;
}

}  // namespace

std::string model_json(const Model& model) {
  return model_to_json(model).dump(1) + "\n";
}

Model parse_model(std::string_view text, const std::string& where) {
  try {
    return model_from_json(json::parse(text), where);
  } catch (const json::exception& error) {
    throw InputError(fmt::format("{}: not a well-formed critter model: {}", where, error.what()));
  } catch (const InputError& error) {
    const std::string message = error.what();
    if (message.rfind(where, 0) == 0) throw;
    throw InputError(fmt::format("{}: {}", where, message));
  }
}

Model load_model(const std::filesystem::path& model_json) {
  std::ifstream in(model_json, std::ios::binary);
  if (!in) {
    throw InputError(fmt::format("cannot open the model {} (write one with critter learn)",
                                 model_json.string()));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_model(text.str(), model_json.string());
}

void save_model(const Model& model, const std::filesystem::path& dir, const ReportInputs& report) {
  // Every text is made first; then the folder is created and the files written under temporary
  // names and moved into place together, so that a failure, or a kill, leaves as little as can
  // be: nothing, but in the moments of writing.
  std::vector<std::pair<std::string, std::string>> texts;
  texts.emplace_back("model.json", model_json(model));
  texts.emplace_back("distance.svg", distance_figure(model));
  texts.emplace_back("sweep.svg", sweep_figure(model));
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    texts.emplace_back(fmt::format("formation_{}.svg", k), formation_figure(model, k));
    if (!model.sensoria[k].action_space) continue;
    texts.emplace_back(fmt::format("amvf_{}.svg", k), amvf_figure(model, k));
    texts.emplace_back(fmt::format("components_{}.svg", k), components_figure(model, k));
    texts.emplace_back(fmt::format("spectrum_{}.svg", k), spectrum_figure(model, k));
    texts.emplace_back(fmt::format("coefficients_{}.svg", k), coefficient_figure(model, k));
  }
  texts.emplace_back("report.html", report_html(model, report));
  OutputFolder folder(dir);
  std::vector<std::unique_ptr<AtomicFile>> files;
  for (const auto& [name, text] : texts) {
    files.push_back(std::make_unique<AtomicFile>(dir / name));
    files.back()->write(text);
  }
  for (auto& file : files) file->commit();
  folder.keep();
}

}  // namespace critter
