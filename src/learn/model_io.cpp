// model.json written and read back, and the folder of a saved model.
#include "critter/model_io.hpp"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <future>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "critter/error.hpp"
#include "critter/motion.hpp"
#include "history/history_internal.hpp"
#include "learn/options_json.hpp"
#include "report/figures.hpp"
#include "util/atomic_file.hpp"
#include "util/cleanup.hpp"
#include "util/json_value.hpp"

namespace critter {
namespace {

using nlohmann::json;

// The model.json version this critter writes; it reads 1 and 2. Version 2 may hold any array
// as a reference to an NPY file beside model.json, and save_model writes every array of more
// than kInlineValues values so: numbers as float32, sensor indices (mcrt, the sweep's groups) as
// int32.
constexpr int kVersion = 2;
constexpr std::size_t kInlineValues = 65536;

// A value that a model.json may leave out (a hand-written model holding only the primitives to
// diagnose); one that is there must have the right type.
template <class T>
T get_or(const json& j, const char* key, T fallback) {
  return detail::json_value_or<T>(j, key, std::move(fallback));
}

// Arrays taken out of model.json: file name, shape and values, float32 or (integers) int32.
struct OutsideArray {
  std::string name;
  std::size_t rows = 0, columns = 0;
  std::vector<float> values;
  std::vector<std::int32_t> integers;
};

// Where model_to_json puts the arrays above kInlineValues: into model.json (none), or out.
using OutsideArrays = std::vector<OutsideArray>*;

// The reference model.json holds for an array taken out into `name`.
json outside_reference(const std::string& name, std::size_t rows, std::size_t columns,
                       const char* dtype = "<f4") {
  return {{"npy", name}, {"shape", {rows, columns}}, {"dtype", dtype}};
}

// Groups of sense indices (a partition, or one list per sense) above kInlineValues in all, as a
// rows x columns int32 array whose row i is `row(i)`, padded with -1; null when they stay inline.
template <class Row>
json take_out_integers(OutsideArrays outside, const std::string& name, std::size_t rows,
                       std::size_t columns, Row row) {
  if (outside == nullptr || rows * columns <= kInlineValues) return nullptr;
  OutsideArray array{name, rows, columns, {}, {}};
  array.integers.assign(rows * columns, -1);
  for (std::size_t i = 0; i < rows; ++i) {
    const std::vector<std::int32_t> values = row(i);
    std::copy(values.begin(), values.end(),
              array.integers.begin() + static_cast<long>(i * columns));
  }
  outside->push_back(std::move(array));
  return outside_reference(name, rows, columns, "<i4");
}

// model.json's text: objects and arrays of objects or arrays one item per line, indented by
// depth; an array of numbers (or other scalars) on one line, so that a matrix is a row per line.
void write_json(const json& j, std::size_t depth, std::string& out) {
  const auto indent = [&](std::size_t d) { out.append(d, ' '); };
  if (j.is_object()) {
    if (j.empty()) {
      out += "{}";
      return;
    }
    out += "{\n";
    std::size_t k = 0;
    for (const auto& [key, value] : j.items()) {
      indent(depth + 1);
      out += json(key).dump();
      out += ": ";
      write_json(value, depth + 1, out);
      out += ++k < j.size() ? ",\n" : "\n";
    }
    indent(depth);
    out += '}';
  } else if (j.is_array()) {
    const bool scalars =
        std::none_of(j.begin(), j.end(), [](const json& v) { return v.is_structured(); });
    if (j.empty() || scalars) {
      out += '[';
      for (std::size_t k = 0; k < j.size(); ++k) {
        if (k > 0) out += ", ";
        out += j[k].dump();
      }
      out += ']';
      return;
    }
    out += "[\n";
    for (std::size_t k = 0; k < j.size(); ++k) {
      indent(depth + 1);
      write_json(j[k], depth + 1, out);
      out += k + 1 < j.size() ? ",\n" : "\n";
    }
    indent(depth);
    out += ']';
  } else {
    out += j.dump();
  }
}

std::string json_text(const json& j) {
  std::string out;
  write_json(j, 0, out);
  out += '\n';
  return out;
}

// Takes a rows x columns array (row-major, `row(i)` giving row i) out into `name` when there is
// somewhere to put it and it is large; returns its reference, or null to write it inline.
template <class Row>
json take_out(OutsideArrays outside, const std::string& name, std::size_t rows, std::size_t columns,
              Row row) {
  if (outside == nullptr || rows * columns <= kInlineValues) return nullptr;
  OutsideArray array{name, rows, columns, {}, {}};
  array.values.reserve(rows * columns);
  for (std::size_t i = 0; i < rows; ++i) {
    const std::vector<double>& values = row(i);
    if (values.size() != columns) return nullptr;  // ragged: stays inline
    for (double v : values) array.values.push_back(static_cast<float>(v));
  }
  outside->push_back(std::move(array));
  return outside_reference(name, rows, columns);
}

// Reads the arrays that model.json refers to, from the model's folder (none for a text read on
// its own).
class ArrayReader {
 public:
  explicit ArrayReader(std::optional<std::filesystem::path> folder) : folder_(std::move(folder)) {}

  // Whether j is a reference to an NPY file rather than an inline array.
  static bool is_reference(const json& j) { return j.is_object() && j.contains("npy"); }

  // The rows x columns values (row-major) of the reference j at `key`; columns 0 takes the
  // file's.
  std::vector<double> read(const json& j, const std::string& key, std::size_t rows,
                           std::size_t& columns, bool integers = false) const {
    const std::string name = detail::json_value<std::string>(j.at("npy"), key + ".npy");
    if (name.empty() || name == "." || name == ".." ||
        name.find_first_of("/\\") != std::string::npos) {
      throw InputError(fmt::format(
          "{} refers to \"{}\"; an array's file must be a plain file name beside model.json", key,
          detail::printable(name)));
    }
    if (!folder_) {
      throw InputError(fmt::format(
          "{} is in {} beside model.json, and a model parsed from text alone has no folder; read "
          "it with load_model(path to model.json)",
          key, name));
    }
    const std::filesystem::path path = *folder_ / name;
    detail::NpyMatrix m = detail::read_npy_matrix(
        path, fmt::format("model.json holds {} there (keep a model's folder together)", key),
        integers);
    const auto shape = get_or<std::vector<std::size_t>>(j, "shape", {m.rows, m.columns});
    const std::string dtype = get_or<std::string>(j, "dtype", m.dtype);
    if (shape != std::vector<std::size_t>{m.rows, m.columns} || dtype != m.dtype) {
      throw InputError(fmt::format(
          "{}: model.json says {} is {} of shape [{}], but the file holds {} of shape [{}, {}]",
          path.string(), key, dtype, fmt::join(shape, ", "), m.dtype, m.rows, m.columns));
    }
    if (m.rows != rows || (columns != 0 && m.columns != columns)) {
      throw InputError(fmt::format("{}: {} must be {} x {}, not {} x {}", path.string(), key, rows,
                                   columns != 0 ? fmt::format("{}", columns) : "any", m.rows,
                                   m.columns));
    }
    columns = m.columns;
    return std::move(m.values);
  }

  // The int32 array at `key`, rows x columns (columns 0: the file's), each value -1 or an index
  // below `below`; -1 comes out as npos.
  std::vector<std::size_t> indices(const json& j, const std::string& key, std::size_t rows,
                                   std::size_t& columns, std::size_t below) const {
    const std::vector<double> values = read(j, key, rows, columns, true);
    std::vector<std::size_t> out(values.size(), kNone);
    for (std::size_t k = 0; k < values.size(); ++k) {
      const double v = values[k];
      if (v == -1.0) continue;
      if (!(v >= 0.0 && v < static_cast<double>(below))) {
        throw InputError(fmt::format("{}[{}, {}] is {}, not -1 or an index below {}", key,
                                     k / columns, k % columns, v, below));
      }
      out[k] = static_cast<std::size_t>(v);
    }
    return out;
  }

  static constexpr std::size_t kNone = static_cast<std::size_t>(-1);

 private:
  std::optional<std::filesystem::path> folder_;
};

json matrix_json(const std::vector<double>& m, std::size_t n) {
  json rows = json::array();
  for (std::size_t i = 0; i < n; ++i) {
    rows.push_back(std::vector<double>(m.begin() + static_cast<long>(i * n),
                                       m.begin() + static_cast<long>((i + 1) * n)));
  }
  return rows;
}

std::vector<double> matrix_from(const json& rows, std::size_t n, const ArrayReader& arrays,
                                const std::string& key) {
  if (ArrayReader::is_reference(rows)) {
    std::size_t columns = n;
    return arrays.read(rows, key, n, columns);
  }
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

json action_space_json(const ActionSpace& space, std::size_t k, OutsideArrays outside) {
  const std::size_t length = space.mean_field.size();
  const json amvf_fields =
      take_out(outside, fmt::format("amvf_fields_{}.npy", k), space.amvf.size(), length,
               [&](std::size_t i) -> const std::vector<double>& { return space.amvf[i].field; });
  json amvf = json::array();
  for (const auto& b : space.amvf) {
    amvf.push_back({{"box", b.box},
                    {"center", b.center},
                    {"count", b.count},
                    {"used", b.used},
                    {"standard_error", b.standard_error},
                    {"coefficients", b.coefficients},
                    {"explained", b.explained}});
    if (amvf_fields.is_null()) amvf.back()["field"] = b.field;
  }
  const json component_fields = take_out(
      outside, fmt::format("component_fields_{}.npy", k), space.components.size(), length,
      [&](std::size_t i) -> const std::vector<double>& { return space.components[i].field; });
  json components = json::array();
  for (const auto& c : space.components) {
    components.push_back(
        {{"singular_value", c.singular_value}, {"variance_fraction", c.variance_fraction}});
    if (component_fields.is_null()) components.back()["field"] = c.field;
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
  json out = {{"boxes_per_component", space.boxes_per_component},
              {"box_range", space.box_ranges},
              {"amvf", amvf},
              {"mean_field", space.mean_field},
              {"components", components},
              {"primitives", primitives},
              {"noise_singular_value", space.noise_singular_value},
              {"significant_components", space.significant},
              {"rotated_components", space.rotated},
              {"dof", space.dof}};
  if (!amvf_fields.is_null()) out["amvf_fields"] = amvf_fields;
  if (!component_fields.is_null()) out["component_fields"] = component_fields;
  return out;
}

// The fields of `count` items from the reference at `key` (one row each), when there is one.
std::vector<std::vector<double>> fields_from(const json& j, const char* key, std::size_t count,
                                             const ArrayReader& arrays, const std::string& where) {
  std::vector<std::vector<double>> out;
  if (!j.contains(key)) return out;
  std::size_t columns = 0;
  const std::vector<double> values = arrays.read(j[key], where + "." + key, count, columns);
  for (std::size_t i = 0; i < count; ++i) {
    out.emplace_back(values.begin() + static_cast<long>(i * columns),
                     values.begin() + static_cast<long>((i + 1) * columns));
  }
  return out;
}

ActionSpace action_space_from(const json& j, std::size_t action_count, const ArrayReader& arrays,
                              const std::string& where) {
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
  auto amvf_fields = fields_from(j, "amvf_fields", space.amvf.size(), arrays, where);
  for (std::size_t i = 0; i < amvf_fields.size(); ++i)
    space.amvf[i].field = std::move(amvf_fields[i]);
  space.mean_field = get_or<std::vector<double>>(j, "mean_field", {});
  for (const auto& c : get_or<json>(j, "components", json::array())) {
    space.components.push_back({get_or<double>(c, "singular_value", 0.0),
                                get_or<double>(c, "variance_fraction", 0.0),
                                get_or<std::vector<double>>(c, "field", {})});
  }
  auto component_fields =
      fields_from(j, "component_fields", space.components.size(), arrays, where);
  for (std::size_t i = 0; i < component_fields.size(); ++i) {
    space.components[i].field = std::move(component_fields[i]);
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

json model_to_json(const Model& model, OutsideArrays outside) {
  const std::size_t n = model.distances.n;
  // A distance matrix inline (rows of numbers) or taken out.
  const auto distance = [&](const char* name, const std::vector<double>& m) {
    std::vector<double> row;
    json out = take_out(outside, fmt::format("{}.npy", name), n, n,
                        [&](std::size_t i) -> const std::vector<double>& {
                          row.assign(m.begin() + static_cast<long>(i * n),
                                     m.begin() + static_cast<long>((i + 1) * n));
                          return row;
                        });
    return out.is_null() ? matrix_json(m, n) : out;
  };
  // The sweep's partitions as one label per sense (its group's index in the interval's list).
  const json sweep_groups =
      take_out_integers(outside, "sweep_groups.npy", model.sweep.size(), n, [&](std::size_t i) {
        std::vector<std::int32_t> labels(n, -1);
        for (std::size_t g = 0; g < model.sweep[i].groups.size(); ++g) {
          for (std::size_t s : model.sweep[i].groups[g]) {
            if (s < n) labels[s] = static_cast<std::int32_t>(g);
          }
        }
        return labels;
      });
  json sweep = json::array();
  for (const auto& s : model.sweep) {
    sweep.push_back({{"from", s.from}, {"to", s.to}, {"largest", s.largest}});
    if (sweep_groups.is_null()) sweep.back()["groups"] = s.groups;
  }
  std::size_t widest = 0;
  for (const auto& related : model.mcrt) widest = std::max(widest, related.size());
  const json mcrt =
      take_out_integers(outside, "mcrt.npy", model.mcrt.size(), widest, [&](std::size_t i) {
        return std::vector<std::int32_t>(model.mcrt[i].begin(), model.mcrt[i].end());
      });
  json sensoria = json::array();
  for (std::size_t k = 0; k < model.sensoria.size(); ++k) {
    const Sensorium& s = model.sensoria[k];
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
    if (s.action_space) {
      sensoria.back()["action_space"] = action_space_json(*s.action_space, k, outside);
    }
    if (!s.action_note.empty()) sensoria.back()["action_space_note"] = s.action_note;
  }
  json out = {{"format", "critter-model"},
              {"version", kVersion},
              {"senses", model.header.senses},
              {"actions", model.header.actions},
              {"steps", model.steps},
              {"episodes", model.episodes},
              {"parameters", detail::options_json(model.options)},
              {"distance",
               {{"d1", distance("d1", model.distances.d1)},
                {"d2", distance("d2", model.distances.d2)},
                {"d3", distance("d3", model.distances.d3)},
                {"d", distance("d", model.distances.d)}}},
              {"threshold", {{"used", model.threshold}, {"reason", model.threshold_reason}}},
              {"threshold_sweep", sweep},
              {"mcrt", mcrt.is_null() ? json(model.mcrt) : mcrt},
              {"groups", model.groups},
              {"sensoria", sensoria},
              {"out_of_range", model.out_of_range},
              {"dead", model.dead},
              {"box_range", model.box_ranges},
              {"boxes_per_component", model.boxes_per_component},
              {"normalization", normalization_json(model.normalization)}};
  if (!sweep_groups.is_null()) out["threshold_sweep_groups"] = sweep_groups;
  return out;
}

Model model_from_json(const json& j, const std::string& where, const ArrayReader& arrays) {
  if (!j.is_object() || !j.contains("format") || j["format"] != "critter-model") {
    throw InputError(fmt::format(
        "{} is not a critter model: it has no \"format\": \"critter-model\" (write one with "
        "critter learn)",
        where));
  }
  // A model without a version was written by hand, in the form of version 1.
  const json version = j.value("version", json(1));
  if (!version.is_number_integer() || (version != 1 && version != 2)) {
    throw InputError(fmt::format(
        "{}: model version {} is not one this critter reads (1 and 2); learn the history again "
        "with this critter, or read the model with the critter that wrote it",
        where, version.dump()));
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
    model.distances.d1 = matrix_from(d.at("d1"), n, arrays, "distance.d1");
    model.distances.d2 = matrix_from(d.at("d2"), n, arrays, "distance.d2");
    model.distances.d3 = matrix_from(d.at("d3"), n, arrays, "distance.d3");
    model.distances.d = matrix_from(d.at("d"), n, arrays, "distance.d");
  }
  if (j.contains("threshold")) {
    model.threshold = j["threshold"].at("used").get<double>();
    model.threshold_reason = j["threshold"].at("reason").get<std::string>();
  }
  const json sweep = get_or<json>(j, "threshold_sweep", json::array());
  // Version 2 may give each interval's groups as one label per sense (-1: in no group).
  std::vector<std::size_t> labels;
  if (j.contains("threshold_sweep_groups")) {
    std::size_t columns = n;
    labels = arrays.indices(j["threshold_sweep_groups"], "threshold_sweep_groups", sweep.size(),
                            columns, n);
  }
  for (std::size_t i = 0; i < sweep.size(); ++i) {
    const json& s = sweep[i];
    Groups groups;
    if (labels.empty()) {
      groups = detail::json_value<Groups>(s.at("groups"), "groups");
    } else {
      for (std::size_t sense = 0; sense < n; ++sense) {
        const std::size_t g = labels[i * n + sense];
        if (g == ArrayReader::kNone) continue;
        if (groups.size() <= g) groups.resize(g + 1);
        groups[g].push_back(sense);
      }
      for (std::size_t g = 0; g < groups.size(); ++g) {
        if (groups[g].empty()) {
          throw InputError(fmt::format(
              "threshold_sweep_groups: interval {} has no sense in group {} but senses in group {}",
              i, g, groups.size() - 1));
        }
      }
    }
    model.sweep.push_back({s.at("from").get<double>(), s.at("to").get<double>(), std::move(groups),
                           detail::json_value<std::size_t>(s.at("largest"), "largest")});
  }
  if (j.contains("mcrt") && ArrayReader::is_reference(j["mcrt"])) {
    // One row per sense, its list padded with -1.
    std::size_t columns = 0;
    const auto related = arrays.indices(j["mcrt"], "mcrt", n, columns, n);
    model.mcrt.assign(n, {});
    for (std::size_t k = 0; k < related.size(); ++k) {
      if (related[k] != ArrayReader::kNone) model.mcrt[k / columns].push_back(related[k]);
    }
  } else {
    model.mcrt = get_or<Groups>(j, "mcrt", {});
  }
  model.groups = get_or<Groups>(j, "groups", {});
  for (const auto& group : model.groups) {
    for (std::size_t s : group) {
      if (s >= n) throw InputError(fmt::format("group member {} is not a sense index", s));
    }
  }
  for (const auto& s : get_or<json>(j, "sensoria", json::array())) {
    const std::string key = fmt::format("sensoria[{}]", model.sensoria.size());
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
      sensorium.action_space = action_space_from(s["action_space"], model.header.action_count(),
                                                 arrays, key + ".action_space");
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
  // Models from before the choice had the boxes of their options (the paper's 11 by default).
  const std::size_t given = model.options.amvf.boxes_per_component;
  model.boxes_per_component =
      get_or<std::size_t>(j, "boxes_per_component", given == 0 ? kPaperBoxesPerComponent : given);
  if (model.boxes_per_component < 1 || model.boxes_per_component > 1001) {
    throw InputError(fmt::format("\"boxes_per_component\" must be from 1 to 1001, not {}",
                                 model.boxes_per_component));
  }
  if (!model.box_ranges.empty()) {
    // ActionBoxes checks the ranges: their number and that each lies in (0, 1].
    ActionBoxes(model.header.action_count(), 1, model.box_ranges);
  }
  return model;
}

}  // namespace

std::string model_json(const Model& model) {
  return json_text(model_to_json(model, nullptr));
}

namespace {

Model parse_model_in(std::string_view text, const std::string& where, const ArrayReader& arrays) {
  try {
    return model_from_json(json::parse(text), where, arrays);
  } catch (const json::exception& error) {
    throw InputError(fmt::format("{}: not a well-formed critter model: {}", where, error.what()));
  } catch (const InputError& error) {
    const std::string message = error.what();
    if (message.rfind(where, 0) == 0) throw;
    throw InputError(fmt::format("{}: {}", where, message));
  }
}

}  // namespace

Model parse_model(std::string_view text, const std::string& where) {
  return parse_model_in(text, where, ArrayReader(std::nullopt));
}

Model load_model(const std::filesystem::path& model_json) {
  std::ifstream in(model_json, std::ios::binary);
  if (!in) {
    throw InputError(fmt::format("cannot open the model {} (write one with critter learn)",
                                 model_json.string()));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return parse_model_in(text.str(), model_json.string(), ArrayReader(model_json.parent_path()));
}

void save_model(const Model& model, const std::filesystem::path& dir, const ReportInputs& report) {
  // Every text is made first; then the folder is created and the files written under temporary
  // names and moved into place together, so that a failure, or a kill, leaves as little as can
  // be: nothing, but in the moments of writing.
  // The report (its measures against the truth, and its own figures) is made on a thread of its
  // own meanwhile.
  std::future<std::string> html =
      std::async(std::launch::async, [&model, &report] { return report_html(model, report); });
  std::vector<std::pair<std::string, std::string>> texts;
  std::vector<OutsideArray> outside;
  texts.emplace_back("model.json", json_text(model_to_json(model, &outside)));
  for (const OutsideArray& a : outside) {
    texts.emplace_back(a.name, a.integers.empty()
                                   ? detail::npy_float32(a.rows, a.columns, a.values)
                                   : detail::npy_int32(a.rows, a.columns, a.integers));
  }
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
  texts.emplace_back("report.html", html.get());
  OutputFolder folder(dir);
  std::vector<std::unique_ptr<AtomicFile>> files;
  for (const auto& [name, text] : texts) {
    files.push_back(std::make_unique<AtomicFile>(dir / name));
    files.back()->write(text);
    files.back()->flush();
  }
  // A SIGINT or SIGTERM now waits until every file is in place; a kill finds none or all of
  // them, but in the moment of a link each.
  const detail::SignalsHeld held;
  for (auto& file : files) file->commit();
  folder.keep();
}

}  // namespace critter
