#include "tturt/node/digest.hpp"

#include "tturt/yaml_io.hpp"

namespace tturt::node {

std::int64_t Digest(const std::string& text) {
  std::uint64_t h = 14695981039346656037ull;  // FNV-1a 64 offset basis and prime
  for (const unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  const auto d = static_cast<std::int64_t>(h & 0x7FFFFFFFFFFFFFFFull);
  return d == 0 ? 1 : d;
}

namespace {

template <class T>
std::int64_t DigestOf(T value) {
  return Digest(yaml_io::Write([&](Archive* a) { value.Serialize(a); }, "", false));
}

}  // namespace

std::int64_t VehicleDigest(const VehicleParams& vehicle) { return DigestOf(vehicle); }

std::int64_t ServoDigest(double tilt_duration) {
  return Digest(yaml_io::Write([&](Archive* a) { a->Visit({"tilt_duration", "s", ""}, &tilt_duration); }, "", false));
}

std::int64_t ControllerDigest(const ControllerParams& params) { return DigestOf(params); }

}  // namespace tturt::node
