// tturt-sim: the TTURT plant from the core, stepped against the wall clock.
// Subscribes to thrust commands, publishes the vehicle state at the sensor rate.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <map>
#include <random>
#include <string>
#include <stdexcept>
#include <vector>

#include "args.hpp"
#include "realtime_loop.hpp"
#include "tturt/node/config.hpp"
#include "tturt/node/digest.hpp"
#include "tturt/node/signing.hpp"
#include "tturt/node/sim_node.hpp"
#include "tturt/names.hpp"
#include "tturt/scenario.hpp"
#include "tturt/yaml_io.hpp"

namespace {

constexpr const char* kName = "tturt-sim";

constexpr const char* kUsage =
    "usage: tturt-sim [options]\n"
    "  --config FILE             a scenario (YAML, the file of tturt simulate --scenario): vehicle,\n"
    "                            model_error, plant, eta0, simulation.step and .noise, sensors; the\n"
    "                            options below override it\n"
    "  --vehicle NAME|FILE       the vehicle: a shipped name (a file of the shipped vehicles folder, such as\n"
    "                            tturt, the default) or a YAML file\n"
    "  --lcm-url URL             default udpm://239.255.76.67:7668?ttl=0, the SIL's port; the vehicle's\n"
    "                            bus (port 7667) only when given here explicitly\n"
    "  --state-channel NAME      default TTURT_STATE\n"
    "  --thrust-channel NAME     default TTURT_THRUST\n"
    "  --eta0 X Y Z PHI THETA PSI  start pose at rest, m and degrees (default 0)\n"
    "  --tilt-duration S         servo T_tilt (default 0.6)\n"
    "  --step S                  RK4 step (default 0.001)\n"
    "  --sensor-rate HZ          state messages (default 100)\n"
    "  --sensor-delay S          state transport delay (default 0)\n"
    "  --eta-noise M DEG         sensor noise std on eta, positions m and angles degrees (default none)\n"
    "  --nu-noise M_S DEG_S      sensor noise std on nu, m/s and deg/s (default none)\n"
    "  --seed N                  noise seed (default 0)\n"
    "  --thrust-lag S            first-order thrust lag (default none)\n"
    "  --thrust-deadband N       a smaller |command| gives no thrust (default none)\n"
    "  --max-thrust N            the thrusters' limit: every command is scaled within it (default the\n"
    "                            vehicle's, 60 N for TTURT, also for a scenario whose thrusters are ideal:\n"
    "                            a forged command cannot exceed it)\n"
    "  --cg-offset X Y Z         m, at most 1 m (default 0)\n"
    "  --current N E D           earth-frame current, m/s (default 0)\n"
    "  --body-wrench X Y Z K M N constant body-frame disturbance, N and N m (default 0)\n"
    "  --failed-thrusters LIST   failed thrusters, indices 0..3, e.g. 0 2 or 0,2 (default none)\n"
    "  --restrict-xy-in-vertical the paper's simplification\n"
    "  --command-timeout S       zero thrust when no command arrives for S (default 0.5)\n"
    "  --loss P                  state messages lost with probability P (default 0)\n"
    "  --burst P N               a burst of N lost messages starts with probability P (default none)\n"
    "  --duplicate P             messages sent twice with probability P (default 0)\n"
    "  --reorder P               messages overtaken by the next one with probability P (default 0)\n"
    "  --fault-seed N            seed of the injected faults (default 0)\n"
    "  --duration S              stop after S > 0 of simulated time (default: until SIGINT/SIGTERM)\n"
    "  --lockstep                no wall clock: publish each state (utime = simulated time), wait for the\n"
    "                            thrust command of that tick (tturt-controller --lockstep), then step on\n"
    "  --realtime                ask for SCHED_FIFO and locked memory\n"
    "  --stop-with-parent        stop when the starting process dies\n"
    "  --key-file FILE           sign the states and accept only thrust commands signed with this key\n"
    "                            (64 hex digits, mode 600: tturt key new FILE)\n"
    "  --link-id N               this sender's signing link id, 0..255 (default 0)\n"
    "  --controller-source ID    take thrust commands only from the controller of this source id\n"
    "                            (tturt-controller --source); others are counted as foreign. In lockstep\n"
    "                            the first answer pairs without it, and any foreign command is exit 1\n"
    "  --source ID               this plant's id on its states, 1 to 2^53 (default: a random one;\n"
    "                            tturt sil pairs it with tturt-controller --plant-source)\n"
    "  --quiet\n"
    "  --version                 print the version and whether this build signs messages\n"
    "Angles on every command line are in degrees. Exit codes: 0 stopped, 1 failed, 2 bad input.\n";

struct Handlers {
  tturt::node::SimNode* sim;
  tturt::node::SignedLink* link;  // signs the states, checks the commands (or neither, off)
  std::int64_t awaiting = -1;     // lockstep: the utime of the state whose answer is awaited
  std::int64_t published = 0;     // states sent (tturt sil compares them with the states it heard)
  void OnThrust(const lcm::ReceiveBuffer* buffer, const std::string& channel) {
    std::size_t size = 0;
    if (link->Open(channel, buffer->data, buffer->data_size, tturt::apps::RealtimeMicros(), &size) !=
        tturt::node::SignatureVerdict::kAccepted)
      return;  // counted by the link: a forged command never reaches the thrusters
    sim->OnThrustPacket(buffer->data, size, awaiting);  // a foreign one is counted, not applied
  }
  void Publish(lcm::LCM& lc, const std::string& channel, const tturt::msgs::vehicle_state_t& msg) {
    const std::vector<std::uint8_t>& bytes = link->Seal(channel, msg, tturt::apps::RealtimeMicros());
    if (lc.publish(channel, bytes.data(), static_cast<unsigned int>(bytes.size())) == 0) ++published;
  }
};

// Lockstep: no wall clock. Each state goes out stamped with the simulated time; the sim
// steps on once the command of that tick (its utime) has come back.
// Any foreign command ends a lockstep run (exit 1): its result is the quiet run's, bit for
// bit, or a failure that names the traffic, never another result.
void CheckNoForeignTraffic(const tturt::node::SimNode& sim, const std::string& thrust_channel) {
  if (sim.foreign_commands() == 0) return;
  throw std::runtime_error("foreign traffic on " + thrust_channel + ": " + std::to_string(sim.foreign_commands()) +
                           " thrust command(s) not from the paired controller (source " +
                           std::to_string(sim.paired_source()) +
                           ") or not answering the state awaited; a lockstep run takes no other sender");
}

void RunLockstep(lcm::LCM& lc, tturt::node::SimNode& sim, Handlers& handlers, const std::string& state_channel,
                 const std::string& thrust_channel, double duration) {
  using namespace tturt;
  constexpr std::int64_t kCommandTimeoutNs = 10'000'000'000LL;  // a controller that never answers: an error
  while (!apps::g_stop && !(duration >= 0.0 && sim.time() >= duration - 1e-9)) {
    const std::int64_t now_us = std::llround(sim.time() * 1e6);
    const std::vector<msgs::vehicle_state_t> states = sim.Sample(now_us);
    for (const msgs::vehicle_state_t& msg : states) handlers.Publish(lc, state_channel, msg);
    if (!states.empty()) {
      const std::int64_t wanted = states.back().utime, give_up = apps::MonotonicNanos() + kCommandTimeoutNs;
      handlers.awaiting = wanted;
      while (sim.answered_state_utime() != wanted && !apps::g_stop) {
        CheckNoForeignTraffic(sim, thrust_channel);
        if (apps::MonotonicNanos() > give_up)
          throw std::runtime_error("no thrust command for the state at t = " + std::to_string(sim.time()) +
                                   " s within 10 s (is tturt-controller running with --lockstep, or did it stop? its own output says why)");
        // ppoll with the wait mask: SIGINT/SIGTERM are blocked everywhere else, so a wait
        // through lc.handleTimeout would never see a stop signal.
        timespec ts{0, 100000000L};
        pollfd p{lc.getFileno(), POLLIN, 0};
        if (ppoll(&p, 1, &ts, &apps::g_wait_mask) > 0 && (p.revents & POLLIN)) lc.handleTimeout(0);
      }
      CheckNoForeignTraffic(sim, thrust_channel);
    }
    sim.Advance();
  }
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tturt;
  node::SimNodeConfig config;
  VehicleParams nominal;  // the vehicle its states name by digest (the plant's before model error)
  std::string url = names::kSimulatorUrl, state_channel = names::kStateChannel,
              thrust_channel = names::kThrustChannel;
  double duration = -1.0;
  std::int64_t controller_source = 0;  // 0: not paired (lockstep pairs with the first answer)
  std::int64_t source = 0;  // --source: the id on its states (0: a random one)
  node::SigningConfig signing;
  node::SignedLink link;
  bool quiet = false, realtime = false, stop_with_parent = false, lockstep = false;
  try {
    const apps::Args args(argc, argv,
                          {{"config", 1}, {"vehicle", 1}, {"lcm-url", 1}, {"state-channel", 1}, {"thrust-channel", 1}, {"eta0", 6},
                           {"tilt-duration", 1}, {"step", 1}, {"sensor-rate", 1}, {"sensor-delay", 1},
                           {"eta-noise", 2}, {"nu-noise", 2}, {"seed", 1}, {"thrust-lag", 1}, {"thrust-deadband", 1}, {"max-thrust", 1},
                           {"cg-offset", 3}, {"current", 3}, {"body-wrench", 6}, {"failed-thrusters", -1},
                           {"restrict-xy-in-vertical", 0},
                           {"command-timeout", 1}, {"loss", 1}, {"burst", 2}, {"duplicate", 1}, {"reorder", 1},
                           {"fault-seed", 1}, {"lockstep", 0}, {"duration", 1}, {"realtime", 0}, {"quiet", 0}, {"stop-with-parent", 0}, {"key-file", 1}, {"link-id", 1}, {"controller-source", 1}, {"source", 1}, {"help", 0}, {"version", 0}});
    if (args.has("help")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (args.has("version")) {
      std::printf("%s %s (message signing: %s)\n", kName, TTURT_VERSION, node::SigningAvailable() ? "yes" : "no");
      return 0;
    }
    if (args.has("config")) {
      const Scenario scenario = LoadValidatedFile<Scenario>(args.str("config"), {apps::SearchDirs()});
      config = node::SimNodeConfig::FromScenario(scenario);
      nominal = scenario.vehicle;
    }
    if (args.has("vehicle")) {
      yaml_io::ReadFile(apps::ShippedOrPath(args.str("vehicle")),
                        [&](Archive* a) { config.plant.vehicle.Serialize(a); });
      nominal = config.plant.vehicle;
    }
    if (args.has("lcm-url")) url = args.str("lcm-url");
    if (args.has("state-channel")) state_channel = args.str("state-channel");
    if (args.has("thrust-channel")) thrust_channel = args.str("thrust-channel");
    names::CheckChannel("--state-channel", state_channel);
    names::CheckChannel("--thrust-channel", thrust_channel);
    if (args.has("eta0")) {
      Vector6 eta0 = args.vector<Vector6>("eta0");
      CheckTypedPose("--eta0", eta0);
      eta0.tail<3>() *= kDegree;
      config.eta0 = eta0;
    }
    if (args.has("tilt-duration")) config.plant.servo.tilt_duration = args.number("tilt-duration");
    if (args.has("step")) config.step = args.number("step");
    if (args.has("sensor-rate")) config.sensor_rate = args.number("sensor-rate");
    if (args.has("sensor-delay")) config.sensor_delay = args.number("sensor-delay");
    for (const char* name : {"eta-noise", "nu-noise"}) {
      if (!args.has(name)) continue;
      const double linear = args.number(name, 0), angular_deg = args.number(name, 1);
      if (linear < 0.0 || angular_deg < 0.0)
        throw std::invalid_argument(std::string("--") + name + ": the stds must be >= 0");
      if (angular_deg > kMaxTypedAngleDeg)
        throw std::invalid_argument(std::string("--") + name + ": angle std " + args.str(name, 1) + " deg exceeds " +
                                    std::to_string(static_cast<int>(kMaxTypedAngleDeg)) +
                                    " deg; angles are in degrees");
      Vector6 std;
      std << linear, linear, linear, Vector3::Constant(angular_deg * kDegree);
      (std::string(name) == "eta-noise" ? config.noise.eta_std : config.noise.nu_std) = std;
    }
    if (args.has("seed")) config.noise.seed = static_cast<std::uint64_t>(args.number("seed"));
    if (args.has("thrust-lag")) config.plant.thrusters.time_constant = args.number("thrust-lag");
    if (args.has("thrust-deadband")) config.plant.thrusters.deadband = args.number("thrust-deadband");
    if (args.has("max-thrust")) config.plant.thrusters.max_thrust = args.number("max-thrust");
    if (args.has("cg-offset")) {
      config.plant.vehicle.cg_offset = args.vector<Vector3>("cg-offset");
      if (config.plant.vehicle.cg_offset.cwiseAbs().maxCoeff() > 1.0)  // a body is under a metre long
        throw std::invalid_argument("--cg-offset: each component must be at most 1 m, got " + args.str("cg-offset", 0) +
                                    " " + args.str("cg-offset", 1) + " " + args.str("cg-offset", 2) +
                                    "; offsets are in metres");
      nominal.cg_offset = config.plant.vehicle.cg_offset;  // the vehicle's, as the controller's model has it
    }
    if (args.has("current")) config.plant.disturbance.current_ned = args.vector<Vector3>("current");
    if (args.has("body-wrench")) config.plant.disturbance.body_wrench = args.vector<Vector6>("body-wrench");
    if (args.has("failed-thrusters")) {
      std::string list;
      for (const std::string& value : args.all("failed-thrusters")) list += value + ",";
      for (std::size_t start = 0; start < list.size();) {
        const std::size_t comma = list.find(',', start);
        const std::string item = list.substr(start, comma - start);
        start = comma + 1;
        if (item.empty()) continue;
        if (item.size() != 1 || item[0] < '0' || item[0] > '3')
          throw std::invalid_argument("--failed-thrusters: expected indices 0..3, e.g. 0 2 or 0,2, got '" + item +
                                      "'");
        config.plant.thrusters.failed[static_cast<std::size_t>(item[0] - '0')] = true;
      }
    }
    if (args.has("restrict-xy-in-vertical")) config.plant.restrict_xy_in_vertical = true;
    // What its states state: the vehicle as given, after every override (not model error).
    config.vehicle_digest = node::VehicleDigest(nominal);
    // Real thrusters have a limit: the sim applies no command beyond the vehicle's, whoever sent it.
    if (!std::isfinite(config.plant.thrusters.max_thrust))
      config.plant.thrusters.max_thrust = config.plant.vehicle.thrusters.max_thrust;
    if (args.has("command-timeout")) config.command_timeout = args.number("command-timeout");
    if (args.has("loss")) config.faults.loss = args.number("loss");
    if (args.has("burst")) {
      config.faults.burst = args.number("burst", 0);
      config.faults.burst_length = static_cast<std::int64_t>(args.number("burst", 1));
    }
    if (args.has("duplicate")) config.faults.duplicate = args.number("duplicate");
    if (args.has("reorder")) config.faults.reorder = args.number("reorder");
    if (args.has("fault-seed")) config.faults.seed = static_cast<std::uint64_t>(args.number("fault-seed"));
    if (args.has("duration")) {
      duration = args.number("duration");
      if (!(duration > 0.0))
        throw std::invalid_argument("--duration: must be > 0 s, got " + args.str("duration") +
                                    " (leave it out to run until SIGINT/SIGTERM)");
    }
    quiet = args.has("quiet");
    realtime = args.has("realtime");
    stop_with_parent = args.has("stop-with-parent");
    lockstep = args.has("lockstep");
    if (args.has("key-file")) signing.key_file = args.str("key-file");
    if (args.has("link-id")) {
      const double id = args.number("link-id");
      if (!(id >= 0.0 && id <= 255.0 && id == std::floor(id)))
        throw std::invalid_argument("--link-id: must be an integer 0 to 255, got " + args.str("link-id"));
      signing.link_id = static_cast<int>(id);
    }
    const auto id_option = [&](const char* name) -> std::int64_t {
      if (!args.has(name)) return 0;
      const double id = args.number(name);  // a double is exact to 2^53: ids are drawn below
      if (!(id >= 1.0 && id <= 9007199254740992.0 && id == std::floor(id)))
        throw std::invalid_argument(std::string("--") + name + ": must be an integer 1 to 2^53, got " + args.str(name));
      return static_cast<std::int64_t>(id);
    };
    controller_source = id_option("controller-source");
    source = id_option("source");
    config.Validate();
    link = node::SignedLink(signing);  // reads and checks the key file now: a bad one is bad input
  } catch (const std::exception& e) {
    // The core names its fields; say the option that set it instead.
    static const std::map<std::string, std::string> kOptions = {
        {"time_constant", "--thrust-lag"},     {"deadband", "--thrust-deadband"}, {"max_thrust", "--max-thrust"},   {"sensor_rate", "--sensor-rate"},
        {"sensor_delay", "--sensor-delay"},    {"tilt_duration", "--tilt-duration"}, {"step", "--step"},
        {"command_timeout", "--command-timeout"}, {"eta0", "--eta0"}, {"signing.key_file", "--key-file"},
        {"signing.link_id", "--link-id"}};
    std::string message = e.what();
    const std::size_t colon = message.find(':');
    if (colon != std::string::npos) {
      const auto it = kOptions.find(message.substr(0, colon));
      if (it != kOptions.end()) message = it->second + message.substr(colon);
    }
    std::fprintf(stderr, "%s: error: %s (see --help)\n", kName, message.c_str());
    return 2;
  }

  apps::InstallStopHandlers();
  if (stop_with_parent && !apps::StopWithParent()) return 0;
  lcm::LCM lc(url);  // before SCHED_FIFO: LCM's receive thread stays at normal priority
  if (!apps::OpenLcm(lc, kName, url)) return 2;
  std::random_device entropy;  // a random id unless given: a second plant's states show as foreign
  node::SimNode sim(config, source > 0 ? source
                                       : static_cast<std::int64_t>(
                                             (static_cast<std::uint64_t>(entropy()) << 32 | entropy()) >> 12) + 1);
  if (controller_source > 0) sim.PairWith(controller_source);
  Handlers handlers{&sim, &link};
  lc.subscribe(thrust_channel, &Handlers::OnThrust, &handlers)->setQueueCapacity(lockstep ? apps::kLockstepQueueCapacity
                                                                                          : 8);
  apps::SetUpRealtimeScheduling(kName, realtime, 40, quiet);
  apps::LockMemory(kName, realtime, quiet);
  if (!quiet)
    std::fprintf(stderr, "%s: plant at %g Hz, states at %g Hz on %s (%s), thrust from %s%s\n", kName,
                 1.0 / config.step, config.sensor_rate, url.c_str(), state_channel.c_str(), thrust_channel.c_str(),
                 link.enabled() ? ", signed" : "");

  int status = 0;
  try {
    if (lockstep) RunLockstep(lc, sim, handlers, state_channel, thrust_channel, duration);
    else apps::RunFixedRate(lc, 1.0 / config.step, [&](const apps::TickTiming& timing) {
      // Behind the wall clock after an overrun: catch up, so simulated time keeps pace.
      // Each catch-up step is stamped with its own deadline, so utimes keep advancing.
      const std::int64_t step_us = static_cast<std::int64_t>(config.step * 1e6 + 0.5);
      for (std::int64_t k = 0; k <= timing.missed_deadlines; ++k) {
        const std::int64_t stamp = timing.now_us - (timing.missed_deadlines - k) * step_us;
        for (const msgs::vehicle_state_t& msg : sim.Sample(stamp)) handlers.Publish(lc, state_channel, msg);
        sim.Advance();
      }
      if (duration >= 0.0 && sim.time() >= duration - 1e-9) apps::g_stop = 1;
    });
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: stopped: %s at t = %.3f s\n", kName, e.what(), sim.time());
    status = 1;
  }
  if (!quiet) {
    std::fprintf(stderr,
                 "%s: stopped at t = %.3f s after %lld thrust commands (%lld rejected, %lld foreign), %lld states "
                 "published\n",
                 kName, sim.time(), static_cast<long long>(sim.commands_received()),
                 static_cast<long long>(sim.rejected_packets()), static_cast<long long>(sim.foreign_commands()),
                 static_cast<long long>(handlers.published));
    if (link.enabled()) apps::PrintSignatureRefusals(kName, link.counts());
  }
  return status;
}
