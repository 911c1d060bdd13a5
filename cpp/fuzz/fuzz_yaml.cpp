// libFuzzer target: every text as the daemon's configuration and as a scenario, through
// the strict YAML reader and the validators. A finding is a crash, a sanitizer report or
// an exception other than the ParamError (std::invalid_argument) that names the bad input.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "tturt/node/config.hpp"
#include "tturt/scenario.hpp"
#include "tturt/yaml_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace tturt;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    (void)node::ParseControllerConfig(text, "fuzz.yaml");
  } catch (const std::invalid_argument&) {  // a refusal naming the input: what bad input gets
  }
  try {
    Scenario scenario;
    // No search dirs: a file named inside must not reach the disk's files.
    (void)yaml_io::Read(text, "fuzz.yaml", [&](Archive* a) { scenario.Serialize(a); }, {}, "/nonexistent");
    scenario.Validate();
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
