// History NPY pairs: senses.npy (T x ns) and actions.npy (T x na) in one folder, read a block
// of rows at a time. The format is numpy's own (NEP 1): a magic string, a version, a header
// length and a Python dict literal with 'descr', 'fortran_order' and 'shape'.
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <bit>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include <sys/types.h>

#include "critter/error.hpp"
#include "history/history_internal.hpp"
#include "util/atomic_file.hpp"
#include "util/file.hpp"

namespace critter::detail {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the NPY reader and writer assume a little-endian machine");

constexpr std::string_view kMagic = "\x93NUMPY";

// On x86-64 the compiler makes a version of each check for AVX-512 and one for AVX2 beside the
// plain one, and the loader picks the widest this machine runs.
#if defined(__x86_64__)
#define CRITTER_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define CRITTER_VECTOR_CLONES
#endif

// Whether no value is infinite or NaN (none has an exponent of all ones): a branchless loop
// the compiler runs on vector lanes, where checking value after value took 5 % of learning
// from NPY.
CRITTER_VECTOR_CLONES bool all_finite(const double* values, std::size_t n) {
  constexpr std::uint64_t kExponent = 0x7ff0000000000000u;
  std::uint64_t bad = 0;
  for (std::size_t k = 0; k < n; ++k) {
    bad |= (std::bit_cast<std::uint64_t>(values[k]) & kExponent) == kExponent ? 1u : 0u;
  }
  return bad == 0;
}

// Whether every value lies in [-1, 1] (NaN does not), the same way.
CRITTER_VECTOR_CLONES bool all_in_unit_range(const double* values, std::size_t n) {
  std::uint64_t bad = 0;
  for (std::size_t k = 0; k < n; ++k) bad |= std::abs(values[k]) <= 1.0 ? 0u : 1u;
  return bad == 0;
}

// One open .npy file: a 2-D float array, (labels) a column of integers, or (integers) a 2-D
// integer array.
class NpyArray {
 public:
  // `missing` ends the message when the file cannot be opened: what the file is for.
  explicit NpyArray(
      std::filesystem::path path, bool labels = false,
      std::string_view missing = "an NPY history is a folder holding senses.npy and actions.npy",
      bool integers = false)
      : path_(std::move(path)), labels_(labels), integers_(integers) {
    file_.reset(std::fopen(path_.c_str(), "rb"));
    if (file_ == nullptr) {
      throw InputError(
          fmt::format("cannot open {}: {}; {}", path_.string(), std::strerror(errno), missing));
    }
    parse_header();
  }
  NpyArray(const NpyArray&) = delete;
  NpyArray& operator=(const NpyArray&) = delete;

  std::size_t rows() const { return rows_; }
  std::size_t columns() const { return columns_; }
  // The dtype as the header wrote it: "<f4", "<f8", "<i4" or "<i8".
  const std::string& dtype() const { return descr_; }
  const std::filesystem::path& path() const { return path_; }

  // Reads the next `count` labels (an array of integers).
  void read_labels(std::size_t count, std::int64_t* out) {
    if (count == 0) return;
    if (item_size_ == 8) {
      read_exact(out, count * 8);
    } else {
      narrow_.resize(count);
      read_exact(narrow_.data(), count * 4);
      for (std::size_t k = 0; k < count; ++k) out[k] = narrow_[k];
    }
  }

  // Moves past the next `count` rows without reading them.
  void skip_rows(std::size_t count) {
    const auto bytes = static_cast<off_t>(count * columns_ * item_size_);
    if (count > 0 && fseeko(file_.get(), bytes, SEEK_CUR) != 0) {
      fail(fmt::format("cannot seek past {} rows: {}", count, std::strerror(errno)));
    }
  }

  // Reads the next `count` rows as doubles into out (count x columns).
  void read_rows(std::size_t count, double* out) {
    const std::size_t values = count * columns_;
    if (values == 0) return;
    if (integers_) {
      std::vector<std::int64_t> wide(values);
      read_labels(values, wide.data());
      for (std::size_t k = 0; k < values; ++k) out[k] = static_cast<double>(wide[k]);
    } else if (item_size_ == 8) {
      read_exact(out, values * 8);
    } else {
      scratch_.resize(values);
      read_exact(scratch_.data(), values * 4);
      for (std::size_t k = 0; k < values; ++k) out[k] = scratch_[k];
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const { throw InputError(path_, 0, 0, what); }

  void read_exact(void* out, std::size_t bytes) {
    if (std::fread(out, 1, bytes, file_.get()) != bytes) {
      fail("the data ends early; the file is truncated");
    }
  }

  // The text after `'key':` in the header dict, or fail naming the missing key.
  std::string_view value_of(std::string_view dict, std::string_view key) const {
    const std::string quoted_key = fmt::format("'{}'", key);
    std::size_t at = dict.find(quoted_key);
    if (at == std::string_view::npos) {
      fail(fmt::format("the NPY header has no {} entry; write the file with numpy.save",
                       quoted_key));
    }
    at = dict.find(':', at + quoted_key.size());
    if (at == std::string_view::npos) fail("the NPY header is malformed");
    std::string_view rest = dict.substr(at + 1);
    while (!rest.empty() && rest.front() == ' ') rest.remove_prefix(1);
    return rest;
  }

  void parse_header() {
    char preamble[10];
    if (std::fread(preamble, 1, 8, file_.get()) != 8 || std::string_view(preamble, 6) != kMagic) {
      fail("not an NPY file (it does not start with \\x93NUMPY); write it with numpy.save");
    }
    const int major = static_cast<unsigned char>(preamble[6]);
    std::size_t header_length = 0;
    std::size_t offset = 0;
    if (major == 1) {
      unsigned char length[2];
      if (std::fread(length, 1, 2, file_.get()) != 2) fail("the NPY header is truncated");
      header_length = length[0] | (std::size_t{length[1]} << 8);
      offset = 10;
    } else if (major == 2 || major == 3) {
      unsigned char length[4];
      if (std::fread(length, 1, 4, file_.get()) != 4) fail("the NPY header is truncated");
      header_length = length[0] | (std::size_t{length[1]} << 8) | (std::size_t{length[2]} << 16) |
                      (std::size_t{length[3]} << 24);
      offset = 12;
    } else {
      fail(fmt::format("NPY format version {} is not supported (1, 2 and 3 are)", major));
    }
    // A header longer than the file is not read into memory.
    const std::uintmax_t size = std::filesystem::file_size(path_);
    if (offset + header_length > size) {
      fail("the NPY header is truncated");
    }
    std::string dict(header_length, '\0');
    if (std::fread(dict.data(), 1, header_length, file_.get()) != header_length) {
      fail("the NPY header is truncated");
    }
    offset += header_length;

    // descr: the dtype.
    std::string_view descr = value_of(dict, "descr");
    if (descr.empty() || descr.front() != '\'') {
      fail("the dtype is structured; save a plain 2-D float array");
    }
    descr = descr.substr(1, descr.find('\'', 1) - 1);
    descr_ = std::string(descr);
    if (integers_) {
      if (descr != "<i8" && descr != "<i4") {
        fail(fmt::format("dtype '{}' is not supported here; save integers (<i4 or <i8)", descr));
      }
      item_size_ = descr == "<i8" ? 8 : 4;
    } else if (labels_) {
      if (descr != "<i8" && descr != "<i4") {
        fail(
            fmt::format("dtype '{}' is not supported for episode labels; save integers "
                        "(numpy.asarray(labels, dtype=numpy.int64))",
                        descr));
      }
      item_size_ = descr == "<i8" ? 8 : 4;
    } else if (descr == "<f8" || descr == "<f4") {
      item_size_ = descr == "<f8" ? 8 : 4;
    } else if (descr == ">f8" || descr == ">f4") {
      fail(fmt::format("the data is big-endian ('{}'); convert it with a.astype('<f{}')", descr,
                       descr.back()));
    } else {
      fail(
          fmt::format("dtype '{}' is not supported; save float32 or float64 "
                      "(a.astype(numpy.float64))",
                      descr));
    }

    // fortran_order: must be False.
    if (value_of(dict, "fortran_order").starts_with("True")) {
      fail("the array is in Fortran order; save numpy.ascontiguousarray(a)");
    }

    // shape: a 2-tuple.
    std::string_view shape = value_of(dict, "shape");
    if (shape.empty() || shape.front() != '(') fail("the NPY header's shape is malformed");
    shape = shape.substr(1, shape.find(')') - 1);
    std::vector<std::size_t> dims;
    while (!shape.empty()) {
      while (!shape.empty() && (shape.front() == ' ' || shape.front() == ','))
        shape.remove_prefix(1);
      if (shape.empty()) break;
      std::size_t dim = 0;
      const auto [stop, error] = std::from_chars(shape.data(), shape.data() + shape.size(), dim);
      if (error == std::errc::result_out_of_range) {
        fail("the NPY header's shape has a dimension too large for any file");
      }
      if (error != std::errc()) fail("the NPY header's shape is malformed");
      dims.push_back(dim);
      shape.remove_prefix(static_cast<std::size_t>(stop - shape.data()));
    }
    if (labels_ && (dims.size() == 1 || (dims.size() == 2 && dims[1] == 1))) {
      dims.resize(2, 1);
    } else if (labels_) {
      fail(
          fmt::format("the array has shape ({}) but episode labels are one per step, shape "
                      "(steps,)",
                      fmt::join(dims, ", ")));
    }
    if (dims.size() != 2) {
      fail(
          fmt::format("the array has shape ({}) but must be 2-D (steps x components); for one "
                      "component save a.reshape(-1, 1)",
                      fmt::join(dims, ", ")));
    }
    rows_ = dims[0];
    columns_ = dims[1];

    // The data must be all there; a shape whose size overflows cannot be.
    const std::uintmax_t actual = size;
    const std::uintmax_t room = std::numeric_limits<std::uintmax_t>::max() / item_size_;
    if (columns_ > 0 && rows_ > (room - offset) / columns_) {
      fail(
          fmt::format("the header promises {} x {} values, more than any file holds; it holds "
                      "{} bytes",
                      rows_, columns_, actual));
    }
    const std::uintmax_t expected = offset + rows_ * columns_ * item_size_;
    if (actual < expected) {
      fail(
          fmt::format("the file is truncated: its header promises {} x {} values ({} bytes) but "
                      "it holds {} bytes",
                      rows_, columns_, expected, actual));
    }
    if (actual > expected) {
      fail(
          fmt::format("the file holds {} bytes after its {} x {} array; it is not a single "
                      "array written by numpy.save",
                      actual - expected, rows_, columns_));
    }
  }

  std::filesystem::path path_;
  detail::UniqueFile file_;
  bool labels_ = false;
  bool integers_ = false;
  std::string descr_;
  std::size_t item_size_ = 8;
  std::size_t rows_ = 0;
  std::size_t columns_ = 0;
  std::vector<float> scratch_;
  std::vector<std::int32_t> narrow_;
};

std::vector<std::string> default_names(std::string_view prefix, std::size_t count) {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < count; ++k) names.push_back(fmt::format("{}{}", prefix, k));
  return names;
}

class NpyHistoryReader final : public HistoryReader {
 public:
  explicit NpyHistoryReader(const std::filesystem::path& folder)
      : HistoryReader(folder), senses_(folder / "senses.npy"), actions_(folder / "actions.npy") {
    if (senses_.rows() != actions_.rows()) {
      throw InputError(
          fmt::format("{}: senses.npy has {} steps but actions.npy has {}; both "
                      "need one row per step",
                      folder.string(), senses_.rows(), actions_.rows()));
    }
    header_.senses = default_names("s_", senses_.columns());
    header_.actions = default_names("a_", actions_.columns());
    read_names(folder / "names.json");
    check_header(header_, folder);
    if (std::filesystem::exists(folder / "episodes.npy")) {
      episodes_.emplace(folder / "episodes.npy", true);
      header_.episodes = true;
      if (episodes_->rows() != senses_.rows()) {
        throw InputError(
            fmt::format("{}: senses.npy has {} steps but episodes.npy has {} labels; "
                        "both need one per step",
                        folder.string(), senses_.rows(), episodes_->rows()));
      }
    }
  }

  std::size_t skip(std::size_t steps) override {
    const std::size_t rows = std::min(steps, senses_.rows() - steps_read_);
    senses_.skip_rows(rows);
    actions_.skip_rows(rows);
    if (episodes_) episodes_->skip_rows(rows);
    steps_read_ += rows;
    return rows;
  }

  bool read(HistoryChunk& chunk, std::size_t max_steps) override {
    const std::size_t ns = header_.sense_count();
    const std::size_t na = header_.action_count();
    const std::size_t rows = std::min(max_steps, senses_.rows() - steps_read_);
    chunk.first = steps_read_;
    chunk.steps = rows;
    chunk.sense_count = ns;
    chunk.action_count = na;
    chunk.senses.resize(rows * ns);
    chunk.actions.resize(rows * na);
    senses_.read_rows(rows, chunk.senses.data());
    actions_.read_rows(rows, chunk.actions.data());
    chunk.episodes.resize(episodes_ ? rows : 0);
    if (episodes_) episodes_->read_labels(rows, chunk.episodes.data());
    // The values are checked at once; where one is wrong, again one by one to tell which.
    const bool ok = all_finite(chunk.senses.data(), rows * ns) &&
                    all_in_unit_range(chunk.actions.data(), rows * na);
    for (std::size_t r = 0; !ok && r < rows; ++r) {
      for (std::size_t c = 0; c < ns; ++c) {
        const double value = chunk.senses[r * ns + c];
        if (!std::isfinite(value)) {
          throw InputError(senses_.path(), 0, 0,
                           fmt::format("senses[{}, {}] ('{}') is {}; values must be finite",
                                       steps_read_ + r, c, header_.senses[c], value));
        }
      }
      for (std::size_t c = 0; c < na; ++c) {
        const double value = chunk.actions[r * na + c];
        if (!(value >= -1.0 && value <= 1.0)) {
          throw InputError(actions_.path(), 0, 0,
                           fmt::format("actions[{}, {}]: {}", steps_read_ + r, c,
                                       action_range_message(header_.actions[c], value)));
        }
      }
    }
    steps_read_ += rows;
    if (rows == 0) check_length_at_end();
    return rows > 0;
  }

 private:
  void read_names(const std::filesystem::path& path) {
    if (!std::filesystem::exists(path)) return;
    std::ifstream in(path);
    nlohmann::json names;
    try {
      names = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& error) {
      throw InputError(path, 0, 0, fmt::format("not valid JSON: {}", error.what()));
    }
    if (!names.is_object()) {
      throw InputError(path, 0, 0,
                       "names.json must be an object {\"senses\": [...], \"actions\": [...]}");
    }
    auto take = [&](const char* key, std::vector<std::string>& target) {
      if (!names.contains(key)) return;
      const auto& list = names[key];
      if (!list.is_array() || list.size() != target.size()) {
        throw InputError(path, 0, 0,
                         fmt::format("'{}' must list {} names, one per column of {}.npy", key,
                                     target.size(), key));
      }
      for (std::size_t k = 0; k < target.size(); ++k) {
        if (!list[k].is_string()) {
          throw InputError(path, 0, 0, fmt::format("'{}'[{}] is not a string", key, k));
        }
        target[k] = list[k].get<std::string>();
      }
    };
    take("senses", header_.senses);
    take("actions", header_.actions);
  }

  NpyArray senses_;
  NpyArray actions_;
  std::optional<NpyArray> episodes_;
};

// A version 1.0 header padded to 128 bytes, enough for any shape.
std::string npy_header(std::string_view descr, std::string_view shape) {
  std::string dict =
      fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': {}, }}", descr, shape);
  constexpr std::size_t kTotal = 128;
  dict.resize(kTotal - 10 - 1, ' ');
  dict += '\n';
  std::string text(kMagic);
  text += '\x01';
  text += '\x00';
  text += static_cast<char>(dict.size() & 0xff);
  text += static_cast<char>(dict.size() >> 8);
  return text + dict;
}

// A float64 .npy file whose row count is patched into the header when the file is closed.
// With labels, a column of int64 episode labels, shape (rows,).
class NpyArrayWriter {
 public:
  NpyArrayWriter(const std::filesystem::path& path, std::size_t columns, bool labels = false)
      : file_(path), columns_(columns), labels_(labels) {
    file_.write(header(0));
  }

  void append(std::span<const double> row) { add(row.data(), row.size()); }
  void append_label(std::int64_t label) { add(&label, 1); }

  void close() {
    flush();
    file_.seek(0);
    file_.write(header(rows_));
    file_.commit();
  }

 private:
  std::string header(std::size_t rows) const {
    return npy_header(labels_ ? "<i8" : "<f8", labels_ ? fmt::format("({},)", rows)
                                                       : fmt::format("({}, {})", rows, columns_));
  }

  // Appends the bytes of one row (8-byte values, as the file holds them).
  template <typename T>
  void add(const T* values, std::size_t count) {
    static_assert(sizeof(T) == 8);
    const auto* bytes = reinterpret_cast<const char*>(values);
    buffer_.insert(buffer_.end(), bytes, bytes + count * sizeof(T));
    ++rows_;
    if (buffer_.size() >= (std::size_t{1} << 20)) flush();
  }

  void flush() {
    file_.write(buffer_.data(), buffer_.size());
    buffer_.clear();
  }

  AtomicFile file_;
  std::size_t columns_;
  bool labels_;
  std::size_t rows_ = 0;
  std::vector<char> buffer_;
};

class NpyHistoryWriter final : public HistoryWriter {
 public:
  NpyHistoryWriter(const std::filesystem::path& folder, const HistoryHeader& header)
      : folder_(folder),
        senses_(folder / "senses.npy", header.sense_count()),
        actions_(folder / "actions.npy", header.action_count()) {
    header_ = header;
    path_ = folder;
    if (header.episodes) episodes_.emplace(folder / "episodes.npy", 1, true);
  }

  void write(std::span<const double> senses, std::span<const double> actions,
             std::int64_t episode) override {
    check_step(senses, actions);
    senses_.append(senses);
    actions_.append(actions);
    if (episodes_) episodes_->append_label(episode);
    ++steps_written_;
  }

  void close() override {
    const nlohmann::json names = {{"senses", header_.senses}, {"actions", header_.actions}};
    AtomicFile names_file(path_ / "names.json");
    names_file.write(names.dump(1) + "\n");
    senses_.close();
    actions_.close();
    if (episodes_) {
      episodes_->close();
    } else {
      // Labels left by an earlier history in the folder would be read as this one's.
      std::error_code ignored;
      std::filesystem::remove(path_ / "episodes.npy", ignored);
    }
    names_file.commit();
    folder_.keep();
  }

 private:
  OutputFolder folder_;  // created if missing, removed again when the writer fails
  NpyArrayWriter senses_;
  NpyArrayWriter actions_;
  std::optional<NpyArrayWriter> episodes_;
};

}  // namespace

std::size_t npy_history_steps(const std::filesystem::path& folder) {
  return NpyArray(folder / "senses.npy").rows();
}

NpyMatrix read_npy_matrix(const std::filesystem::path& path, std::string_view missing,
                          bool integers) {
  NpyArray array(path, false, missing, integers);
  NpyMatrix out;
  out.rows = array.rows();
  out.columns = array.columns();
  out.dtype = array.dtype();
  out.values.resize(out.rows * out.columns);
  array.read_rows(out.rows, out.values.data());
  return out;
}

std::string npy_float32(std::size_t rows, std::size_t columns, std::span<const float> values) {
  std::string out = npy_header("<f4", fmt::format("({}, {})", rows, columns));
  const auto* bytes = reinterpret_cast<const char*>(values.data());
  out.append(bytes, values.size() * sizeof(float));
  return out;
}

std::string npy_int32(std::size_t rows, std::size_t columns, std::span<const std::int32_t> values) {
  std::string out = npy_header("<i4", fmt::format("({}, {})", rows, columns));
  const auto* bytes = reinterpret_cast<const char*>(values.data());
  out.append(bytes, values.size() * sizeof(std::int32_t));
  return out;
}

std::unique_ptr<HistoryReader> open_npy_history(const std::filesystem::path& folder) {
  return std::make_unique<NpyHistoryReader>(folder);
}

std::unique_ptr<HistoryWriter> create_npy_writer(const std::filesystem::path& folder,
                                                 const HistoryHeader& header) {
  return std::make_unique<NpyHistoryWriter>(folder, header);
}

}  // namespace critter::detail
