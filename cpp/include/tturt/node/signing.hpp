// Signed messages, after MAVLink 2's message signing: with a shared secret key, every
// message a daemon sends carries a trailer after its LCM encoding,
//
//   "TSG1" | link id (1 byte) | timestamp (8 bytes, big-endian, us) | HMAC-SHA256 (32 bytes)
//
// the HMAC taken over a domain tag, the channel name, the encoded message, the link id
// and the timestamp. A receiver with the key accepts a message only when the HMAC is
// right, its timestamp is within max_age of its own clock, and the timestamp is later
// than the last accepted on the same stream (channel, link id): unsigned, forged,
// cross-channel, replayed and old messages are refused and counted. The timestamp is
// the wall clock (CLOCK_REALTIME: hosts are expected to be synchronised, e.g. by NTP,
// well within max_age), made strictly increasing by the sender.
//
// The cryptography is OpenSSL's libcrypto (HMAC through EVP_MAC, a constant-time
// compare). A build without it (SigningAvailable() false) still runs unsigned, and
// refuses a configured key file, saying why.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "tturt/serialize.hpp"

namespace tturt::node {

/// Section `signing` of tturt-controller's file; tturt-sim's --key-file / --link-id.
struct SigningConfig {
  std::string key_file;  ///< the shared key (64 hex digits); empty: signing off
  int link_id = 0;       ///< 0..255: this sender's link; streams are (channel, link id)
  double max_age = 0.5;  ///< s: a signature timestamp further from this host's clock is refused

  bool enabled() const { return !key_file.empty(); }
  void Serialize(Archive* a);
  /// Throws std::invalid_argument naming the field ("signing.link_id: ..."); a key file
  /// in a build without libcrypto is an error.
  void Validate() const;
};

/// True when this build has message signing (OpenSSL's libcrypto was found).
bool SigningAvailable();

inline constexpr std::size_t kKeyBytes = 32;
inline constexpr std::size_t kMacBytes = 32;
inline constexpr char kSignatureMagic[4] = {'T', 'S', 'G', '1'};
inline constexpr std::size_t kSignatureBytes = sizeof kSignatureMagic + 1 + 8 + kMacBytes;  ///< 45

using Key = std::array<std::uint8_t, kKeyBytes>;

/// Reads a key file: 64 hexadecimal digits (32 bytes; `openssl rand -hex 32`), blank lines
/// and `#` comments allowed. Refuses, naming the file: a missing or unreadable file, a
/// file that other users may read or write (chmod 600, as ssh asks of its keys), anything
/// but one 32-byte key, and an all-zero key. Throws std::invalid_argument.
Key ReadKeyFile(const std::string& path);

enum class SignatureVerdict {
  kAccepted,      ///< authentic, fresh and new (or signing off)
  kUnsigned,      ///< no signature trailer
  kBadSignature,  ///< wrong HMAC: forged, tampered, another key or another channel
  kReplayed,      ///< authentic, but not later than the last accepted on its stream
  kOld,           ///< authentic, but its timestamp is further than max_age from now
};
const char* ToString(SignatureVerdict verdict);

struct SignatureCounts {
  std::int64_t accepted = 0, unsigned_messages = 0, bad_signature = 0, replayed = 0, old = 0;
  std::int64_t rejected() const { return unsigned_messages + bad_signature + replayed + old; }
};

/// One daemon's end of the signed links: seals what it sends, opens what it receives.
/// Off (no key file): Open accepts every packet whole and Seal only encodes. No
/// allocation per message once each channel has been seen (the buffers are reused).
class SignedLink {
 public:
  /// Reads the key file when one is configured (throws std::invalid_argument).
  explicit SignedLink(const SigningConfig& config = {});
  ~SignedLink();
  SignedLink(SignedLink&&) noexcept;
  SignedLink& operator=(SignedLink&&) noexcept;

  bool enabled() const { return enabled_; }

  /// Checks a packet received on `channel` at wall-clock time wall_us. Accepted: the
  /// message is the first *payload_size bytes. Anything else is counted.
  SignatureVerdict Open(std::string_view channel, const void* data, std::size_t size, std::int64_t wall_us,
                        std::size_t* payload_size);

  /// `payload` (an encoded message) as sent on `channel` at wall_us: signed when
  /// enabled. The returned buffer is reused by the next call.
  const std::vector<std::uint8_t>& Seal(std::string_view channel, const void* payload, std::size_t size,
                                        std::int64_t wall_us);
  /// An LCM message, encoded and sealed.
  template <typename Msg>
  const std::vector<std::uint8_t>& Seal(std::string_view channel, const Msg& msg, std::int64_t wall_us) {
    const int size = msg.getEncodedSize();
    encoded_.resize(static_cast<std::size_t>(size));
    msg.encode(encoded_.data(), 0, size);
    return Seal(channel, encoded_.data(), encoded_.size(), wall_us);
  }

  const SignatureCounts& counts() const { return counts_; }

 private:
  struct Mac;  // libcrypto's HMAC context (absent without it)
  void Compute(std::string_view channel, const std::uint8_t* payload, std::size_t size, std::uint8_t link,
               std::int64_t timestamp, std::uint8_t* mac);

  bool enabled_ = false;
  std::uint8_t link_id_ = 0;
  std::int64_t max_age_us_ = 0;
  std::int64_t last_sent_ = 0;  // timestamps sent: strictly increasing
  std::unique_ptr<Mac> mac_;
  // Last accepted timestamp per stream. Only subscribed channels reach Open, and only
  // an authentic message adds an entry: a forger cannot grow it.
  std::map<std::string, std::array<std::int64_t, 256>, std::less<>> last_received_;
  std::vector<std::uint8_t> encoded_, sealed_;
  SignatureCounts counts_;
};

}  // namespace tturt::node
