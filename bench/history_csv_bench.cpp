// CSV history reading throughput, MB/s, on a critter-world history of 200 000 steps (about
// 75 MB) written once to the temporary folder. BM_CsvRead's argument is the parsing threads.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "critter/critter_world.hpp"
#include "critter/history.hpp"
#include "critter/simulate.hpp"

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

void BM_CsvRead(benchmark::State& state) {
  const auto& path = history_file();
  const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
  critter::HistoryChunk chunk;
  for (auto _ : state) {
    auto reader = critter::open_history(path);
    reader->set_threads(static_cast<std::size_t>(state.range(0)));
    double sum = 0;
    while (reader->read(chunk)) sum += chunk.senses[0];
    benchmark::DoNotOptimize(sum);
  }
  state.SetBytesProcessed(state.iterations() * bytes);
}
BENCHMARK(BM_CsvRead)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CsvWrite(benchmark::State& state) {
  const auto source = critter::read_history(history_file());
  const auto out = std::filesystem::temp_directory_path() / "critter-bench-write.csv";
  for (auto _ : state) critter::write_history(out, source, critter::HistoryFormat::csv);
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(std::filesystem::file_size(out)));
  std::filesystem::remove(out);
}
BENCHMARK(BM_CsvWrite)->Unit(benchmark::kMillisecond);

}  // namespace
