// The CSV history reader: any bytes as a file, read to its end in chunks, on 1 parsing thread
// with rows the general way only, and on 2 with the plain way through rows
// (history/plain_row.hpp) tried first: the same values, to the bit, and the same error.
#include <bit>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "critter/history.hpp"
#include "fuzz_util.hpp"
#include "history/plain_row.hpp"

namespace {

struct Outcome {
  std::vector<double> values;  // the senses of every step, then the actions of every step
  std::string error;           // the InputError's message, or empty
};

Outcome read(const std::filesystem::path& path, std::size_t threads, bool plain_rows) {
  using namespace critter;
  detail::use_plain_rows(plain_rows);
  Outcome out;
  try {
    auto reader = open_history(path);
    reader->set_threads(threads);
    HistoryChunk chunk;
    std::vector<double> actions;
    while (reader->read(chunk, 37)) {
      out.values.insert(out.values.end(), chunk.senses.begin(), chunk.senses.end());
      actions.insert(actions.end(), chunk.actions.begin(), chunk.actions.end());
    }
    out.values.insert(out.values.end(), actions.begin(), actions.end());
  } catch (const InputError& error) {
    out.error = error.what();
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = critter::fuzz::scratch() / "h.csv";
  critter::fuzz::write(path, std::string_view(reinterpret_cast<const char*>(data), size));
  // One thread the general way against two the plain way: every difference is a finding, of
  // the threads or of the plain way. (Before an error the two hand out different steps: one
  // thread its chunks read whole, two the blocks parsed whole.)
  const Outcome general = read(path, 1, false);
  const Outcome plain = read(path, 2, true);
  bool same = plain.error == general.error &&
              (!plain.error.empty() || plain.values.size() == general.values.size());
  for (std::size_t k = 0; same && plain.error.empty() && k < plain.values.size(); ++k) {
    same = std::bit_cast<std::uint64_t>(plain.values[k]) ==
           std::bit_cast<std::uint64_t>(general.values[k]);
  }
  if (!same) std::abort();
  return 0;
}
