// model.json and truth files as the loaders read them: any text. A model that loads must write
// back to a model that loads the same.
#include <cstdlib>

#include "critter/model_io.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace critter;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  fuzz::expect_only_input_errors([&] {
    const Model model = parse_model(text, "model.json");
    const Model again = parse_model(model_json(model), "again");
    if (model_json(again) != model_json(model)) std::abort();
  });
  fuzz::expect_only_input_errors([&] { parse_truth(text, "truth.json"); });
  return 0;
}
