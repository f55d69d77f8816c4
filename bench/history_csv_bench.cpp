// CSV history reading throughput on a critter-world history of 200 000 steps (about 73 MB) written
// once to the temporary folder, against its ceiling in the same run: BM_PageCacheRead reads the
// file as `cat file > /dev/null` does (read(2) into one buffer, from the page cache). BM_CsvRead's
// arguments are the parsing threads and whether rows take the plain way (history/plain_row.hpp,
// AVX-512) or only the general one; its CPU time is the whole process's. BM_FromChars parses the
// file's fields alone with std::from_chars, the general way's parser, and BM_PlainRows its rows
// alone the plain way; BM_LaneRows the lane way alone, which the plain way tries first, and
// BM_WindowRows the plain way without it.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <unistd.h>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "critter/critter_world.hpp"
#include "critter/history.hpp"
#include "critter/simulate.hpp"
#include "history/plain_row.hpp"

namespace {

const std::filesystem::path& history_file() {
  static const std::filesystem::path path = [] {
    auto file = std::filesystem::temp_directory_path() / "critter-bench-history.csv";
    critter::CritterWorld world;
    critter::SimulateOptions options;
    options.steps = 200000;
    options.figure_steps = 0;
    critter::simulate_to_files(world, options, file, critter::HistoryFormat::csv, std::nullopt);
    return file;
  }();
  return path;
}

std::int64_t file_bytes() {
  return static_cast<std::int64_t>(std::filesystem::file_size(history_file()));
}

void BM_PageCacheRead(benchmark::State& state) {
  const auto& path = history_file();
  std::vector<char> buffer(std::size_t{1} << 17);  // cat's buffer size
  for (auto _ : state) {
    const int fd = ::open(path.c_str(), O_RDONLY);
    if (fd < 0) state.SkipWithError("cannot open the history");
    std::size_t total = 0;
    for (ssize_t got; (got = ::read(fd, buffer.data(), buffer.size())) > 0;) {
      total += static_cast<std::size_t>(got);
    }
    ::close(fd);
    benchmark::DoNotOptimize(total);
  }
  state.SetBytesProcessed(state.iterations() * file_bytes());
}
BENCHMARK(BM_PageCacheRead)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CsvRead(benchmark::State& state) {
  const auto& path = history_file();
  if (state.range(1) == 1 && !critter::detail::plain_rows_available()) {
    state.SkipWithError("this machine lacks the AVX-512 the plain way through rows needs");
  }
  const bool before = critter::detail::use_plain_rows(state.range(1) == 1);
  critter::HistoryChunk chunk;
  for (auto _ : state) {
    auto reader = critter::open_history(path);
    reader->set_threads(static_cast<std::size_t>(state.range(0)));
    double sum = 0;
    while (reader->read(chunk)) sum += chunk.senses[0];
    benchmark::DoNotOptimize(sum);
  }
  critter::detail::use_plain_rows(before);
  state.SetBytesProcessed(state.iterations() * file_bytes());
}
// Arguments: parsing threads, and whether rows take the plain way (1) or only the general one.
BENCHMARK(BM_CsvRead)
    ->ArgNames({"threads", "plain"})
    ->Args({1, 1})
    ->Args({2, 1})
    ->Args({1, 0})
    ->Args({2, 0})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// The file's text and where each field of its rows begins and ends.
struct Fields {
  std::string text;
  std::vector<std::pair<std::size_t, std::size_t>> spans;
};

const Fields& fields() {
  static const Fields result = [] {
    Fields f;
    std::ifstream in(history_file(), std::ios::binary);
    std::stringstream whole;
    whole << in.rdbuf();
    f.text = whole.str();
    const std::size_t end = f.text.size();
    for (std::size_t start = f.text.find('\n') + 1; start < end;) {
      std::size_t stop = start;
      while (stop < end && f.text[stop] != ',' && f.text[stop] != '\n') ++stop;
      f.spans.emplace_back(start, stop);
      start = stop + 1;
    }
    return f;
  }();
  return result;
}

template <typename Parse>
void parse_fields(benchmark::State& state, const Parse& parse) {
  const Fields& f = fields();
  for (auto _ : state) {
    double sum = 0;
    for (const auto& [start, stop] : f.spans) {
      double value = 0;
      parse(f.text.data() + start, f.text.data() + stop, value);
      sum += value;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(state.iterations() * file_bytes());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.spans.size()));
}

void BM_FromChars(benchmark::State& state) {
  parse_fields(state, [](const char* first, const char* last, double& value) {
    std::from_chars(first, last, value);
  });
}
BENCHMARK(BM_FromChars)->Unit(benchmark::kMillisecond);

// The plain way through every row, or (lanes_only) the lane way alone, which the plain way tries
// first, or (with lanes false) the plain way with the lane way switched off.
void plain_rows(benchmark::State& state, bool lanes_only, bool lanes = true) {
  if (!critter::detail::plain_rows_available() ||
      (lanes_only && !critter::detail::lane_rows_available())) {
    state.SkipWithError("this machine lacks the AVX-512 the plain way through rows needs");
    return;
  }
  const Fields& f = fields();
  const auto header = critter::open_history(history_file())->header();
  std::vector<critter::detail::ColumnRole> roles(header.sense_count(),
                                                 critter::detail::ColumnRole::sense);
  roles.resize(roles.size() + header.action_count(), critter::detail::ColumnRole::action);
  std::vector<double> senses(header.sense_count()), actions(header.action_count());
  // The rows: from a line's first field to the next line's.
  std::vector<std::string_view> rows;
  for (std::size_t k = 0; k < f.spans.size(); k += roles.size()) {
    const std::size_t first = f.spans[k].first, last = f.spans[k + roles.size() - 1].second;
    rows.emplace_back(f.text.data() + first, last - first);
  }
  const auto parse =
      lanes_only ? critter::detail::parse_lane_row : critter::detail::parse_plain_row;
  const bool lanes_before = critter::detail::use_lane_rows(lanes);
  // A row the way declines is left out, and counted.
  std::int64_t declined = 0;
  for (auto _ : state) {
    double sum = 0;
    declined = 0;
    for (const auto row : rows) {
      if (parse(row, roles.size(), roles.data(), senses.data(), actions.data())) {
        sum += senses[0];
      } else {
        ++declined;
      }
    }
    benchmark::DoNotOptimize(sum);
  }
  critter::detail::use_lane_rows(lanes_before);
  state.counters["declined_rows"] = static_cast<double>(declined);
  state.SetBytesProcessed(state.iterations() * file_bytes());
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(f.spans.size()));
}

void BM_PlainRows(benchmark::State& state) {
  plain_rows(state, false);
}
BENCHMARK(BM_PlainRows)->Unit(benchmark::kMillisecond);

void BM_LaneRows(benchmark::State& state) {
  plain_rows(state, true);
}
BENCHMARK(BM_LaneRows)->Unit(benchmark::kMillisecond);

void BM_WindowRows(benchmark::State& state) {
  plain_rows(state, false, false);
}
BENCHMARK(BM_WindowRows)->Unit(benchmark::kMillisecond);

void BM_CsvWrite(benchmark::State& state) {
  const auto source = critter::read_history(history_file());
  const auto out = std::filesystem::temp_directory_path() / "critter-bench-write.csv";
  for (auto _ : state) critter::write_history(out, source, critter::HistoryFormat::csv);
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(std::filesystem::file_size(out)));
  std::filesystem::remove(out);
  std::filesystem::remove(critter::truth_path_for(out));
}
BENCHMARK(BM_CsvWrite)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
