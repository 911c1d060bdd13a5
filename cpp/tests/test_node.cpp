// The daemons' logic: signed messages (a pinned HMAC-SHA256 vector), strict decoding and
// the controller node's gating of thrust.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <limits>
#include <fstream>
#include <string>
#include <vector>

#include "test_util.hpp"
#include "tturt/node/controller_node.hpp"
#include "tturt/node/signing.hpp"
#include "tturt/node/translators.hpp"

namespace tturt::node {
namespace {

using test::V6;

constexpr std::int64_t kWall = 1'765'000'000'000'000;  // us, an arbitrary wall-clock time
const char kChannel[] = "TTURT_STATE";
// Key bytes 0x01..0x20; the MAC computed by Python's hmac module:
//   body = b"tturt message signature v1\0" + struct.pack(">I", len(channel)) + channel
//          + payload + bytes([link_id]) + struct.pack(">Q", timestamp)
//   hmac.new(key, body, hashlib.sha256).hexdigest()
const char kKeyHex[] = "0102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f20";
const char kPayload[] = "tturt signing test vector";
const char kExpectedMac[] = "93c163aeb767acb27e0a0ecae90e7d06d3af628c462ef3a040afdde2682bf83b";

std::string Hex(const std::uint8_t* data, std::size_t size) {
  std::string out;
  char buf[3];
  for (std::size_t i = 0; i < size; ++i) {
    std::snprintf(buf, sizeof buf, "%02x", data[i]);
    out += buf;
  }
  return out;
}

// The key files written, removed when the test program ends.
struct KeyFiles {
  std::vector<std::string> paths;
  ~KeyFiles() {
    for (const std::string& p : paths) std::remove(p.c_str());
  }
};
KeyFiles key_files;

std::string WriteKey(const std::string& name, const std::string& content, mode_t mode = 0600) {
  // Per process: ctest -j runs the cases of this file side by side.
  const std::string path = ::testing::TempDir() + "/tturt_test_" + std::to_string(::getpid()) + "_" + name;
  std::remove(path.c_str());
  key_files.paths.push_back(path);
  {
    std::ofstream out(path);
    out << "# a tturt signing key\n" << content << "\n";
  }
  ::chmod(path.c_str(), mode);
  return path;
}

SigningConfig Signing(const std::string& key_file, int link_id = 0) {
  SigningConfig c;
  c.key_file = key_file;
  c.link_id = link_id;
  return c;
}

class SignedLinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!SigningAvailable()) GTEST_SKIP() << "built without OpenSSL's libcrypto (TTURT_SIGNING)";
    key_ = WriteKey("key", kKeyHex);
  }
  std::string key_;
};

TEST_F(SignedLinkTest, TheTrailerIsThePinnedHmacSha256) {
  SignedLink link(Signing(key_, 7));
  const std::vector<std::uint8_t>& sealed = link.Seal(kChannel, kPayload, sizeof kPayload - 1, kWall);
  const std::size_t n = sizeof kPayload - 1;
  ASSERT_EQ(sealed.size(), n + kSignatureBytes);
  EXPECT_EQ(std::string(sealed.begin(), sealed.begin() + static_cast<long>(n)), kPayload);
  EXPECT_EQ(std::string(sealed.begin() + static_cast<long>(n), sealed.begin() + static_cast<long>(n) + 4), "TSG1");
  EXPECT_EQ(sealed[n + 4], 7);
  EXPECT_EQ(Hex(sealed.data() + n + 5, 8), "0006454216075000");  // kWall, big-endian
  EXPECT_EQ(Hex(sealed.data() + n + 13, kMacBytes), kExpectedMac);
}

TEST_F(SignedLinkTest, RefusesTamperedReplayedOldForeignAndUnsignedMessages) {
  SignedLink sender(Signing(key_, 1)), receiver(Signing(key_));
  const std::vector<std::uint8_t> good = sender.Seal(kChannel, kPayload, sizeof kPayload - 1, kWall);
  std::size_t size = 0;
  auto open = [&](const std::vector<std::uint8_t>& p, std::int64_t wall, const char* channel = kChannel) {
    return receiver.Open(channel, p.data(), p.size(), wall, &size);
  };
  std::vector<std::uint8_t> tampered = good;
  tampered[3] ^= 0x01;  // one bit of the message
  EXPECT_EQ(open(tampered, kWall), SignatureVerdict::kBadSignature);
  std::vector<std::uint8_t> restamped = good;
  restamped[good.size() - kMacBytes - 1] ^= 0x01;  // one bit of the timestamp
  EXPECT_EQ(open(restamped, kWall), SignatureVerdict::kBadSignature);
  EXPECT_EQ(open(good, kWall, "TTURT_THRUST"), SignatureVerdict::kBadSignature);  // another channel
  EXPECT_EQ(open(std::vector<std::uint8_t>(good.begin(), good.end() - 1), kWall), SignatureVerdict::kUnsigned);
  EXPECT_EQ(open(std::vector<std::uint8_t>(kPayload, kPayload + sizeof kPayload - 1), kWall),
            SignatureVerdict::kUnsigned);
  EXPECT_EQ(open(good, kWall + 2'000'000), SignatureVerdict::kOld);  // 2 s later: beyond max_age 0.5 s
  EXPECT_EQ(open(good, kWall + 100'000), SignatureVerdict::kAccepted);
  EXPECT_EQ(size, sizeof kPayload - 1);  // the message without its signature
  EXPECT_EQ(open(good, kWall + 100'000), SignatureVerdict::kReplayed);
  const SignatureCounts& c = receiver.counts();
  EXPECT_EQ(c.accepted, 1);
  EXPECT_EQ(c.bad_signature, 3);
  EXPECT_EQ(c.unsigned_messages, 2);
  EXPECT_EQ(c.old, 1);
  EXPECT_EQ(c.replayed, 1);
  // Another key never verifies.
  SignedLink stranger(Signing(WriteKey("other", std::string(63, '7') + "8"), 1));
  const std::vector<std::uint8_t> forged = stranger.Seal(kChannel, kPayload, sizeof kPayload - 1, kWall + 200'000);
  EXPECT_EQ(open(forged, kWall + 200'000), SignatureVerdict::kBadSignature);
}

TEST(KeyFile, IsCheckedBeforeUse) {  // with or without libcrypto
  const std::string key = WriteKey("key", kKeyHex);
  EXPECT_EQ(ReadKeyFile(key)[0], 0x01);
  EXPECT_EQ(ReadKeyFile(key)[31], 0x20);
  EXPECT_THROW(ReadKeyFile(WriteKey("readable", kKeyHex, 0644)), std::invalid_argument);  // others may read it
  EXPECT_THROW(ReadKeyFile(WriteKey("short", std::string(kKeyHex).substr(1))), std::invalid_argument);
  EXPECT_THROW(ReadKeyFile(WriteKey("zero", std::string(64, '0'))), std::invalid_argument);
  EXPECT_THROW(ReadKeyFile(WriteKey("nothex", std::string(63, 'a') + "g")), std::invalid_argument);
  EXPECT_THROW(ReadKeyFile(::testing::TempDir() + "/tturt_test_missing"), std::invalid_argument);
}

TEST(SignedLink, AKeyFileTurnsItOnOrIsRefusedWithoutLibcrypto) {
  const SigningConfig config = Signing(WriteKey("key", kKeyHex));
  if (SigningAvailable()) EXPECT_TRUE(SignedLink(config).enabled());
  else EXPECT_THROW(SignedLink{config}, std::invalid_argument);
}

TEST(SignedLink, OffItPassesEveryPacketWhole) {
  SignedLink off;
  EXPECT_FALSE(off.enabled());
  std::size_t size = 0;
  EXPECT_EQ(off.Open(kChannel, kPayload, 5, kWall, &size), SignatureVerdict::kAccepted);
  EXPECT_EQ(size, 5u);
  EXPECT_EQ(off.Seal(kChannel, kPayload, 5, kWall).size(), 5u);
}

TEST(Translators, DecodeTakesExactlyOneWellFormedMessage) {
  VehicleState s;
  s.utime = 123;
  s.eta = V6(1, 2, 3, 0.1, 0.2, 0.3);
  s.alpha = 0.5;
  const std::vector<std::uint8_t> bytes = Encode(ToMessage(s));
  msgs::vehicle_state_t msg;
  ASSERT_TRUE(Decode(bytes.data(), bytes.size(), msg));
  const VehicleState back = FromMessage(msg);
  EXPECT_EQ(back.utime, 123);
  EXPECT_EQ(back.eta, s.eta);
  EXPECT_EQ(back.alpha, 0.5);
  EXPECT_FALSE(Decode(bytes.data(), bytes.size() - 1, msg));  // truncated
  std::vector<std::uint8_t> longer = bytes;
  longer.push_back(0);
  EXPECT_FALSE(Decode(longer.data(), longer.size(), msg));  // trailing bytes
  msgs::setpoint_t other;
  EXPECT_FALSE(Decode(bytes.data(), bytes.size(), other));  // another type's fingerprint
}

class ControllerNodeTest : public ::testing::Test {
 protected:
  static ControllerNodeConfig Config() {
    ControllerNodeConfig c;
    c.limits.setpoint_speed = std::numeric_limits<double>::infinity();  // track the set point at once
    c.limits.setpoint_turn_rate = std::numeric_limits<double>::infinity();
    return c;
  }
  void SendState(ControllerNode& node, std::int64_t now, const Vector6& eta) {
    VehicleState s;
    s.utime = now;
    s.eta = eta;
    const std::vector<std::uint8_t> p = Encode(ToMessage(s));
    node.OnStatePacket(p.data(), p.size(), now);
  }
  void SendSetpoint(ControllerNode& node, std::int64_t now, const Vector6& eta_d) {
    Setpoint s;
    s.utime = now;
    s.eta_d = eta_d;
    const std::vector<std::uint8_t> p = Encode(ToMessage(s));
    node.OnSetpointPacket(p.data(), p.size(), now);
  }
  static double MaxThrust(const msgs::thrust_command_t& c) {
    double m = 0.0;
    for (double f : c.thrust) m = std::max(m, std::abs(f));
    return m;
  }
};

TEST_F(ControllerNodeTest, ThrustsOnlyWithAFreshStateAndASetPoint) {
  ControllerNode node(Config());
  const std::int64_t t0 = 10'000'000;
  EXPECT_EQ(MaxThrust(node.Tick(t0)), 0.0);  // nothing heard
  SendState(node, t0, Vector6::Zero());
  EXPECT_EQ(MaxThrust(node.Tick(t0 + 10'000)), 0.0);  // no set point yet
  SendSetpoint(node, t0 + 10'000, V6(0.5, 0, 0, 0, 0, 0));
  SendState(node, t0 + 20'000, Vector6::Zero());
  const msgs::thrust_command_t& cmd = node.Tick(t0 + 20'000);
  EXPECT_GT(MaxThrust(cmd), 1.0);
  EXPECT_LE(MaxThrust(cmd), VehicleParams::TturtThrusters().max_thrust);
  EXPECT_EQ(cmd.state_utime, t0 + 20'000);
  EXPECT_EQ(cmd.configuration, msgs::thrust_command_t::CONFIGURATION_HORIZONTAL);
  // 0.2 s without a state (timeout 0.1 s): zero thrust, and the status says why.
  EXPECT_EQ(MaxThrust(node.Tick(t0 + 220'000)), 0.0);
  const msgs::controller_status_t status = node.Status(t0 + 220'000);
  EXPECT_NE(status.faults & msgs::controller_status_t::FAULT_STATE_STALE, 0);
  EXPECT_EQ(status.states_received, 2);
  EXPECT_EQ(status.setpoints_received, 1);
}

TEST_F(ControllerNodeTest, RefusesBadInputs) {
  ControllerNode node(Config());
  const std::int64_t t0 = 10'000'000;
  const std::uint8_t junk[5] = {1, 2, 3, 4, 5};
  node.OnStatePacket(junk, sizeof junk, t0);
  SendState(node, t0, V6(std::numeric_limits<double>::quiet_NaN(), 0, 0, 0, 0, 0));
  SendSetpoint(node, t0, V6(0, 0, -5.0, 0, 0, 0));  // above the surface: outside the workspace
  const msgs::controller_status_t status = node.Status(t0);
  EXPECT_EQ(status.rejected_packets, 1);
  EXPECT_EQ(status.rejected_states, 1);
  EXPECT_EQ(status.rejected_setpoints, 1);
  EXPECT_EQ(status.states_received, 0);
  EXPECT_EQ(MaxThrust(node.Tick(t0)), 0.0);
}

TEST(ControllerConfig, FilesAreParsedAndValidated) {
  const ControllerNodeConfig c = ParseControllerConfig("loop:\n  rate: 200\ncontroller:\n  law: pd\n");
  EXPECT_EQ(c.rate, 200.0);
  EXPECT_DOUBLE_EQ(c.controller.control_period, 0.005);
  EXPECT_EQ(c.controller.law, ControlLaw::kPD);
  try {
    ParseControllerConfig("loop:\n  rate: 5000\n", "c.yaml");
    FAIL() << "a 5 kHz loop was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("loop.rate"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("c.yaml:2"), std::string::npos) << e.what();
  }
  // The configuration written parses back to the same text.
  EXPECT_EQ(FormatControllerConfig(ParseControllerConfig(FormatControllerConfig(c))), FormatControllerConfig(c));
}

}  // namespace
}  // namespace tturt::node

// Received stamps are any int64: a forged state near INT64_MIN made `utime - now` overflow
// (undefined behaviour; found by fuzz_messages, caught by this test under UBSan in CI).
TEST(ControllerNode, StampsAtTheEndsOfInt64AreJudgedWithoutOverflow) {
  using namespace tturt;
  node::ControllerNode controller(node::ControllerNodeConfig{}, 7);
  std::int64_t taken = 0;
  for (const std::int64_t utime : {std::numeric_limits<std::int64_t>::min() + 2816, std::int64_t{-1},
                                   std::numeric_limits<std::int64_t>::max() - 5}) {
    msgs::vehicle_state_t state{};
    state.utime = utime;
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(state.getEncodedSize()));
    state.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    taken = controller.states_received();
    controller.OnStatePacket(bytes.data(), bytes.size(), 1'010'000);
    (void)controller.Tick(1'020'000);
    (void)controller.Status(std::numeric_limits<std::int64_t>::max() - 1);
  }
  EXPECT_EQ(controller.states_received(), taken);  // the one from the far future is refused
}
