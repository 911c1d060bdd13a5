// Signed messages (signing.hpp): the trailer, the key file, replay and age checks. The
// HMAC is libcrypto's; nothing here is cryptography of our own.
#include "tturt/node/signing.hpp"

#include <sys/stat.h>

#include <cctype>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "tturt/yaml_io.hpp"
#include "validate.hpp"

#if TTURT_HAVE_OPENSSL
#include <openssl/core_names.h>
#include <openssl/crypto.h>
#include <openssl/evp.h>
#include <openssl/params.h>
#endif

namespace tturt::node {
namespace {

// Binds the HMAC to this use: a MAC computed for anything else never verifies here.
constexpr char kDomain[] = "tturt message signature v1";

void PutBigEndian(std::uint64_t v, std::uint8_t* out, int bytes) {
  for (int i = bytes - 1; i >= 0; --i, v >>= 8) out[i] = static_cast<std::uint8_t>(v & 0xff);
}

std::uint64_t GetBigEndian(const std::uint8_t* in, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v = v << 8 | in[i];
  return v;
}

[[noreturn]] void KeyError(const std::string& path, const std::string& why) {
  throw std::invalid_argument("signing.key_file: " + path + ": " + why);
}

}  // namespace

bool SigningAvailable() { return TTURT_HAVE_OPENSSL != 0; }

const char* ToString(SignatureVerdict verdict) {
  switch (verdict) {
    case SignatureVerdict::kAccepted: return "accepted";
    case SignatureVerdict::kUnsigned: return "unsigned";
    case SignatureVerdict::kBadSignature: return "bad_signature";
    case SignatureVerdict::kReplayed: return "replayed";
    case SignatureVerdict::kOld: return "old";
  }
  return "?";
}

void SigningConfig::Serialize(Archive* a) {
  a->Visit({"key_file", "",
            "the shared secret key (64 hex digits, mode 600; `openssl rand -hex 32`), relative to this file; "
            "empty: messages are neither signed nor checked"},
           &key_file);
  a->Visit({"link_id", "", "0 to 255: this sender's link; signatures are checked per (channel, link id)"}, &link_id);
  a->Visit({"max_age", "s",
            "a signed message whose timestamp is further than this from this host's wall clock is refused "
            "(the hosts' clocks must agree well within it)"},
           &max_age);
}

void SigningConfig::Validate() const {
  if (link_id < 0 || link_id > 255) detail::Fail("signing.link_id", "must be 0 to 255, got " + std::to_string(link_id));
  detail::RequirePositive("signing.max_age", max_age);
  if (enabled() && !SigningAvailable())
    detail::Fail("signing.key_file",
                 "this build of tturt has no message signing: OpenSSL's libcrypto was not found when it was built "
                 "(Debian: apt install libssl-dev, then rebuild)");
}

Key ReadKeyFile(const std::string& path) {
  std::string text;
  try {  // a regular file of at most 4 KiB, or refused before it is read
    text = yaml_io::ReadRegularFile(path, 4096, "key file");
  } catch (const ParamError& e) {
    throw std::invalid_argument(std::string("signing.key_file: ") + e.what());
  }
  struct stat info {};
  if (::stat(path.c_str(), &info) != 0) KeyError(path, std::string("cannot read it (") + std::strerror(errno) + ")");
  if (info.st_mode & (S_IRWXG | S_IRWXO)) {
    std::ostringstream mode;
    mode << std::oct << (info.st_mode & 0777);
    KeyError(path, "other users may read or change it (mode " + mode.str() + "): chmod 600 " + path);
  }
  std::istringstream in(text);
  std::string hex, line;
  while (std::getline(in, line)) {
    const std::size_t comment = line.find('#');
    if (comment != std::string::npos) line.resize(comment);
    for (const char c : line) {
      if (std::isspace(static_cast<unsigned char>(c))) continue;
      if (!std::isxdigit(static_cast<unsigned char>(c))) KeyError(path, "expected hexadecimal digits only");
      hex += c;
    }
  }
  if (hex.size() != 2 * kKeyBytes)
    KeyError(path, "expected one key of 64 hex digits (32 bytes), got " + std::to_string(hex.size()) + " digits");
  Key key{};
  for (std::size_t i = 0; i < kKeyBytes; ++i) key[i] = static_cast<std::uint8_t>(std::stoul(hex.substr(2 * i, 2), nullptr, 16));
  bool zero = true;
  for (const std::uint8_t b : key) zero = zero && b == 0;
  if (zero) KeyError(path, "an all-zero key is no secret");
  return key;
}

#if TTURT_HAVE_OPENSSL
struct SignedLink::Mac {
  EVP_MAC* mac = nullptr;
  EVP_MAC_CTX* ctx = nullptr;
  ~Mac() {
    EVP_MAC_CTX_free(ctx);
    EVP_MAC_free(mac);
  }
};
#else
struct SignedLink::Mac {};
#endif

SignedLink::SignedLink(const SigningConfig& config) {
  config.Validate();
  if (!config.enabled()) return;
  const Key key = ReadKeyFile(config.key_file);
  enabled_ = true;
  link_id_ = static_cast<std::uint8_t>(config.link_id);
  max_age_us_ = static_cast<std::int64_t>(config.max_age * 1e6);
#if TTURT_HAVE_OPENSSL
  mac_ = std::make_unique<Mac>();
  mac_->mac = EVP_MAC_fetch(nullptr, "HMAC", nullptr);
  if (mac_->mac) mac_->ctx = EVP_MAC_CTX_new(mac_->mac);
  char digest[] = "SHA256";
  const OSSL_PARAM params[] = {OSSL_PARAM_construct_utf8_string(OSSL_MAC_PARAM_DIGEST, digest, 0),
                               OSSL_PARAM_construct_end()};
  if (!mac_->ctx || EVP_MAC_init(mac_->ctx, key.data(), key.size(), params) != 1)
    throw std::runtime_error("signing: libcrypto could not set up HMAC-SHA256");
#else
  (void)key;  // unreachable: Validate refuses a key file in a build without libcrypto
#endif
  encoded_.reserve(4096);
  sealed_.reserve(4096 + kSignatureBytes);
}

SignedLink::~SignedLink() = default;
SignedLink::SignedLink(SignedLink&&) noexcept = default;
SignedLink& SignedLink::operator=(SignedLink&&) noexcept = default;

void SignedLink::Compute(std::string_view channel, const std::uint8_t* payload, std::size_t size, std::uint8_t link,
                         std::int64_t timestamp, std::uint8_t* mac) {
#if TTURT_HAVE_OPENSSL
  std::uint8_t header[4], tail[9];
  PutBigEndian(channel.size(), header, 4);  // the length first: channel and payload cannot trade bytes
  tail[0] = link;
  PutBigEndian(static_cast<std::uint64_t>(timestamp), tail + 1, 8);
  std::size_t length = 0;
  // Re-initialised with the key set up once (no allocation per message).
  const bool ok = EVP_MAC_init(mac_->ctx, nullptr, 0, nullptr) == 1 &&
                  EVP_MAC_update(mac_->ctx, reinterpret_cast<const unsigned char*>(kDomain), sizeof kDomain) == 1 &&
                  EVP_MAC_update(mac_->ctx, header, sizeof header) == 1 &&
                  EVP_MAC_update(mac_->ctx, reinterpret_cast<const unsigned char*>(channel.data()), channel.size()) == 1 &&
                  EVP_MAC_update(mac_->ctx, payload, size) == 1 && EVP_MAC_update(mac_->ctx, tail, sizeof tail) == 1 &&
                  EVP_MAC_final(mac_->ctx, mac, &length, kMacBytes) == 1 && length == kMacBytes;
  if (!ok) throw std::runtime_error("signing: libcrypto failed to compute an HMAC");
#else
  (void)channel, (void)payload, (void)size, (void)link, (void)timestamp, (void)mac;
#endif
}

SignatureVerdict SignedLink::Open(std::string_view channel, const void* data, std::size_t size, std::int64_t wall_us,
                                  std::size_t* payload_size) {
  *payload_size = size;
  if (!enabled_) return SignatureVerdict::kAccepted;
  const auto* bytes = static_cast<const std::uint8_t*>(data);
  if (data == nullptr || size < kSignatureBytes ||
      std::memcmp(bytes + size - kSignatureBytes, kSignatureMagic, sizeof kSignatureMagic) != 0) {
    ++counts_.unsigned_messages;
    return SignatureVerdict::kUnsigned;
  }
  const std::size_t payload = size - kSignatureBytes;
  const std::uint8_t* trailer = bytes + payload + sizeof kSignatureMagic;
  const std::uint8_t link = trailer[0];
  const auto timestamp = static_cast<std::int64_t>(GetBigEndian(trailer + 1, 8));
  std::uint8_t expected[kMacBytes];
  Compute(channel, bytes, payload, link, timestamp, expected);
#if TTURT_HAVE_OPENSSL
  const bool authentic = CRYPTO_memcmp(expected, trailer + 9, kMacBytes) == 0;
#else
  const bool authentic = false;
#endif
  if (!authentic) {
    ++counts_.bad_signature;
    return SignatureVerdict::kBadSignature;
  }
  // Authentic from here on: only such a message may move the replay window.
  if (timestamp < wall_us - max_age_us_ || timestamp > wall_us + max_age_us_) {
    ++counts_.old;
    return SignatureVerdict::kOld;
  }
  auto stream = last_received_.find(channel);
  if (stream == last_received_.end()) stream = last_received_.emplace(std::string(channel), std::array<std::int64_t, 256>{}).first;
  std::int64_t& last = stream->second[link];
  if (timestamp <= last) {
    ++counts_.replayed;
    return SignatureVerdict::kReplayed;
  }
  last = timestamp;
  ++counts_.accepted;
  *payload_size = payload;
  return SignatureVerdict::kAccepted;
}

const std::vector<std::uint8_t>& SignedLink::Seal(std::string_view channel, const void* payload, std::size_t size,
                                                  std::int64_t wall_us) {
  const auto* bytes = static_cast<const std::uint8_t*>(payload);
  sealed_.assign(bytes, bytes + size);
  if (!enabled_) return sealed_;
  const std::int64_t timestamp = std::max(wall_us, last_sent_ + 1);  // strictly increasing, whatever the clock does
  last_sent_ = timestamp;
  sealed_.resize(size + kSignatureBytes);
  std::uint8_t* trailer = sealed_.data() + size;
  std::memcpy(trailer, kSignatureMagic, sizeof kSignatureMagic);
  trailer[4] = link_id_;
  PutBigEndian(static_cast<std::uint64_t>(timestamp), trailer + 5, 8);
  Compute(channel, sealed_.data(), size, link_id_, timestamp, trailer + 13);
  return sealed_;
}

}  // namespace tturt::node
