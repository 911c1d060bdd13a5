// tturt-controller: the switching PD / PD-SMC in a fixed-rate loop over LCM.
// Subscribes to the state and set point channels, publishes thrust every tick and
// status at the status rate; on SIGINT/SIGTERM publishes an all-zero thrust and exits 0.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "args.hpp"
#include "realtime_loop.hpp"
#include "tturt/node/config.hpp"
#include "tturt/node/controller_node.hpp"

namespace {

constexpr const char* kName = "tturt-controller";
// Messages LCM queues per channel between two loop iterations: a few ticks' worth; a
// flood beyond it is dropped by LCM, not stored.
constexpr int kQueueCapacity = 8;

// A registry's names (names.hpp), as the usage and the errors list them.
std::string Joined(const std::vector<tturt::EnumName>& entries) {
  std::string names;
  for (const tturt::EnumName& n : entries) names += (names.empty() ? "" : ", ") + std::string(n.name);
  return names;
}

std::string PolicyNames() { return Joined(tturt::names::SwitchingPolicyNames()); }
std::string LawNames() { return Joined(tturt::names::ControlLaws()); }

std::string Usage() {
  return std::string("usage: tturt-controller [--config FILE] [--vehicle FILE] [--lcm-url URL] [--rate HZ]\n"
         "                        [--controller LAW] [--tilt-duration S] [--switching-policy NAME]\n"
         "                        [--key-file FILE] [--no-realtime] [--print-config] [--quiet]\n"
         "                        [--stop-with-parent] [--lockstep] [--publish-rollouts] [--source ID]\n"
         "                        [--plant-source ID] [--no-digest-check]\n"
         "  --config FILE      YAML configuration (template: config/controller.yaml; every key in\n"
         "                     docs/parameters.md); built-in defaults otherwise\n"
         "  --vehicle FILE     the controller's vehicle model: a YAML file or a shipped name (a file of the\n"
         "                     shipped vehicles folder, such as tturt); overrides the file's vehicle\n"
         "  --lcm-url URL      overrides lcm.url (default ") + tturt::names::kVehicleUrl + ")\n"
         "  --rate HZ          overrides loop.rate (1..2000 Hz; default 100)\n"
         "  --controller LAW   overrides controller.law: " + LawNames() + "\n"
         "  --tilt-duration S  overrides controller.tilt_duration (s)\n"
         "  --switching-policy NAME\n"
         "                     overrides controller.policy.name (the file's policy options must then be\n"
         "                     options of NAME): " + PolicyNames() + "\n"
         "  --key-file FILE    overrides signing.key_file: sign what it sends, accept only messages signed\n"
         "                     with this key (64 hex digits, mode 600: tturt key new FILE, or\n"
         "                     (umask 077; openssl rand -hex 32 > FILE))\n"
         "  --no-realtime      do not ask for SCHED_FIFO and locked memory\n"
         "  --publish-rollouts sets debug.publish_rollouts: each predictive evaluation's rollouts on\n"
         "                     channels.rollouts (for tturt view --live)\n"
         "  --print-config     print the effective configuration as YAML and exit\n"
         "  --quiet            report problems only (no start, stop and success notices)\n"
         "  --stop-with-parent stop (zero thrust, exit) when the starting process dies\n"
         "  --source ID        this controller's id on its thrust commands, 1 to 2^53 (default: a random\n"
         "                     one; tturt sil pairs it with tturt-sim --controller-source)\n"
         "  --plant-source ID  take states only from the plant of this id (tturt-sim --source); others are\n"
         "                     counted as foreign (controller_status_t.foreign_states), and in lockstep\n"
         "                     end the run with exit 1\n"
         "  --no-digest-check  take states whatever vehicle and tilt duration their digests name (a study of\n"
         "                     a controller that misjudges its servo; tturt sil sets it for one)\n"
         "  --version          print the version and whether this build signs messages\n"
         "  --lockstep         triggered mode for a lockstep SIL: one tick per state, at the state's utime\n"
         "                     (the simulator's clock), no clock of its own; never on a vehicle\n";
}

// The status message when one is due after the tick just run (both loops).
// Every message goes out through the node's link: signed when signing is configured.
// A controller that cannot publish commands nothing: it says so once and stops (exit 1).
std::string g_publish_failure;  // the channel that failed, empty while all is well

template <typename Msg>
void Publish(tturt::node::ControllerNode& node, lcm::LCM& lc, const std::string& channel, const Msg& msg) {
  const std::vector<std::uint8_t>& bytes = node.Seal(channel, msg, tturt::apps::RealtimeMicros());
  if (lc.publish(channel, bytes.data(), static_cast<unsigned int>(bytes.size())) != 0 && g_publish_failure.empty()) {
    g_publish_failure = channel;
    tturt::apps::g_stop = 1;
  }
}

// After each tick: the status when one is due, the rollouts of an evaluation it finished.
void PublishAfterTick(tturt::node::ControllerNode& node, lcm::LCM& lc, const tturt::node::Channels& channels,
                      std::int64_t now_us) {
  if (const tturt::msgs::rollouts_t* rollouts = node.FinishedRollouts()) Publish(node, lc, channels.rollouts, *rollouts);
  if (node.StatusDue()) Publish(node, lc, channels.status, node.Status(now_us));
}

struct Handlers {
  tturt::node::ControllerNode* node;
  lcm::LCM* bus = nullptr;
  const tturt::node::ControllerNodeConfig* config = nullptr;
  // Lockstep: each state is a tick at its own utime (the simulator's clock).
  bool lockstep = false;
  std::int64_t lockstep_now = -1;  // before the first state (utime 0)
  std::int64_t out_of_step_states = 0;  // lockstep: states not later than the last, or another plant's
  std::int64_t plant_source = 0;         // --plant-source (0: any)
  bool mismatch_said = false;            // the parameter mismatch's one line is out
  // loop.tick_on_state: a tick per new state (at most one per half period), else the clock's.
  bool tick_on_state = false;
  std::int64_t last_tick_ns = 0;

  void TickNow(std::int64_t now_ns, bool from_clock) {
    const double period_ns = 1e9 / config->rate;
    const double interval = last_tick_ns > 0 ? static_cast<double>(now_ns - last_tick_ns) : period_ns;
    last_tick_ns = now_ns;
    const std::int64_t start = tturt::apps::MonotonicNanos();
    const tturt::msgs::thrust_command_t& command = node->Tick(now_ns / 1000);
    const double compute_us = static_cast<double>(tturt::apps::MonotonicNanos() - start) / 1e3;
    Publish(*node, *bus, config->channels.thrust, command);
    // The period error is the tick interval's; a clock tick is a state that came late.
    node->RecordTiming(std::abs(interval - period_ns) / 1e3, compute_us, from_clock ? 1 : 0);
    PublishAfterTick(*node, *bus, config->channels, now_ns / 1000);
  }

  std::int64_t Now() const { return lockstep ? std::max<std::int64_t>(lockstep_now, 0) : tturt::apps::MonotonicMicros(); }
  // The message without its signature, or false when the signature is refused (counted).
  bool Admit(const lcm::ReceiveBuffer* buffer, const std::string& channel, std::size_t* size) const {
    return node->Authenticate(channel, buffer->data, buffer->data_size, tturt::apps::RealtimeMicros(), size);
  }
  void OnState(const lcm::ReceiveBuffer* buffer, const std::string& channel) {
    std::size_t size = 0;
    if (!Admit(buffer, channel, &size)) return;
    if (lockstep) {
      tturt::msgs::vehicle_state_t msg;
      if (!tturt::node::Decode(buffer->data, size, msg) || msg.utime <= lockstep_now ||
          (plant_source != 0 && msg.source != plant_source)) {
        // In lockstep the plant sends one state per answer, each later than the last:
        // anything else is another sender's, and the run is no longer the plant's.
        ++out_of_step_states;
        node->OnStatePacket(buffer->data, size, lockstep_now);  // counted, no tick
        tturt::apps::g_stop = 1;
        return;
      }
      lockstep_now = msg.utime;
    }
    const std::int64_t accepted = node->states_received();
    node->OnStatePacket(buffer->data, size, Now());
    if (node->mismatched_states() > 0 && !mismatch_said) {
      mismatch_said = true;
      std::fprintf(stderr, "tturt-controller: error: %s: its states are refused and no thrust is commanded "
                   "(FAULT_PARAMS_MISMATCH); start both daemons from the same vehicle and tilt duration%s\n",
                   node->mismatch().c_str(), lockstep ? ": lockstep run stopped" : "");
      if (lockstep) {
        tturt::apps::g_stop = 1;
        return;
      }
    }
    if (tick_on_state && node->states_received() > accepted) {
      const std::int64_t now = tturt::apps::MonotonicNanos();
      if (static_cast<double>(now - last_tick_ns) >= 0.5e9 / config->rate) TickNow(now, false);
      return;
    }
    if (lockstep) {
      Publish(*node, *bus, config->channels.thrust, node->Tick(lockstep_now));
      PublishAfterTick(*node, *bus, config->channels, lockstep_now);
    }
  }
  void OnSetpoint(const lcm::ReceiveBuffer* buffer, const std::string& channel) {
    std::size_t size = 0;
    if (!Admit(buffer, channel, &size)) return;
    node->OnSetpointPacket(buffer->data, size, Now());
    if (lockstep) Publish(*node, *bus, config->channels.status, node->Status(Now()));  // lockstep: latched, the run can start
  }
  void OnThrust(const lcm::ReceiveBuffer* buffer, const std::string& channel) {  // a second controller?
    std::size_t size = 0;
    if (!Admit(buffer, channel, &size)) return;  // a forged command cannot stop this controller
    node->OnThrustPacket(buffer->data, size, Now());
  }
};

tturt::node::ControllerNodeConfig ReadConfig(const tturt::apps::Args& args) {
  using tturt::node::ControllerNodeConfig;
  std::optional<tturt::SwitchingPolicy> policy;
  if (args.has("switching-policy")) {
    try {
      policy = tturt::PolicyByName(args.str("switching-policy"));
    } catch (const std::invalid_argument& e) {  // "switching_policy: unknown policy 'x'; choose one of ..."
      const std::string what = e.what();
      throw std::invalid_argument("--switching-policy" + what.substr(what.find(':')));
    }
  }
  // The override is applied before the file's policy options are checked against it.
  ControllerNodeConfig config = args.has("config") ? tturt::node::LoadControllerConfig(args.str("config"), policy,
                                                                                     {tturt::apps::SearchDirs()})
                                                   : ControllerNodeConfig{};
  if (policy && !args.has("config")) config.controller.policy.kind = *policy;
  if (args.has("lcm-url")) config.lcm_url = args.str("lcm-url");
  if (args.has("rate")) config.rate = args.number("rate");
  if (args.has("tilt-duration")) config.controller.tilt_duration = args.number("tilt-duration");
  if (args.has("vehicle")) {
    const std::string path = tturt::apps::ShippedOrPath(args.str("vehicle"));
    tturt::yaml_io::ReadFile(path, [&](tturt::Archive* a) { config.model.Serialize(a); });
  }
  if (args.has("controller")) {
    const std::string law = args.str("controller");
    bool known = false;
    for (const tturt::EnumName& n : tturt::names::ControlLaws())
      if (law == n.name) {
        config.controller.law = static_cast<tturt::ControlLaw>(n.value);
        known = true;
      }
    if (!known) throw std::invalid_argument("--controller: expected one of " + LawNames() + ", got '" + law + "'");
  }
  if (args.has("no-realtime")) config.realtime = false;
  if (args.has("publish-rollouts")) config.publish_rollouts = true;
  // Absolute: --print-config then writes a file that finds its key wherever it is kept.
  if (args.has("key-file"))
    config.signing.key_file = std::filesystem::absolute(args.str("key-file")).lexically_normal().string();
  config.Validate();
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tturt;
  node::ControllerNodeConfig config;
  bool quiet = false, stop_with_parent = false, lockstep = false;
  std::int64_t source = 0;  // --source: this controller's id on its commands (0: a random one)
  std::int64_t plant_source = 0;  // --plant-source: the only plant whose states it takes (0: any)
  bool digest_check = true;
  try {
    const apps::Args args(argc, argv,
                          {{"config", 1}, {"vehicle", 1}, {"lcm-url", 1}, {"rate", 1}, {"controller", 1}, {"tilt-duration", 1},
                           {"switching-policy", 1}, {"no-realtime", 0}, {"print-config", 0}, {"quiet", 0},
                           {"stop-with-parent", 0}, {"lockstep", 0}, {"publish-rollouts", 0}, {"key-file", 1}, {"source", 1}, {"plant-source", 1}, {"no-digest-check", 0}, {"help", 0}, {"version", 0}});
    if (args.has("help")) {
      std::fputs(Usage().c_str(), stdout);
      return 0;
    }
    if (args.has("version")) {
      std::printf("%s %s (message signing: %s)\n", kName, TTURT_VERSION, node::SigningAvailable() ? "yes" : "no");
      return 0;
    }
    config = ReadConfig(args);
    quiet = args.has("quiet");
    stop_with_parent = args.has("stop-with-parent");
    lockstep = args.has("lockstep");
    const auto id_option = [&](const char* name) -> std::int64_t {
      if (!args.has(name)) return 0;
      const std::string text = args.str(name);
      char* end = nullptr;
      errno = 0;
      const long long id = std::strtoll(text.c_str(), &end, 10);
      if (errno != 0 || end == text.c_str() || *end != '\0' || id < 1 || id > (1LL << 53))
        throw node::ConfigError(std::string("--") + name + ": must be an integer 1 to 2^53, got " + text);
      return id;
    };
    source = id_option("source");
    plant_source = id_option("plant-source");
    digest_check = !args.has("no-digest-check");
    if (args.has("print-config")) {
      std::fputs(node::FormatControllerConfig(config).c_str(), stdout);
      return 0;
    }
  } catch (const node::ConfigError& e) {
    std::fprintf(stderr, "%s: config error: %s\n", kName, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s (see --help)\n", kName, e.what());
    return 2;
  }

  apps::InstallStopHandlers();
  if (stop_with_parent && !apps::StopWithParent()) return 0;
  // LCM (and its receive thread) first, at normal priority: a flood of foreign packets
  // then costs that thread's time, never the real-time loop's. Only this thread, the
  // control loop, is made SCHED_FIFO, after LCM's threads exist.
  lcm::LCM lc(config.lcm_url);
  if (!apps::OpenLcm(lc, kName, config.lcm_url)) return 2;
  // A random id for this process's commands: another controller's show as a fault.
  std::random_device entropy;
  const std::int64_t source_id =
      source > 0 ? source : static_cast<std::int64_t>((static_cast<std::uint64_t>(entropy()) << 32 | entropy()) >> 12) + 1;
  std::optional<node::ControllerNode> node;
  try {
    node.emplace(config, source_id);  // reads the key file, if one is configured
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: config error: %s\n", kName, e.what());
    return 2;
  }
  node::ControllerNode& controller = *node;
  Handlers handlers{&controller, &lc, &config};
  handlers.lockstep = lockstep;
  handlers.plant_source = plant_source;
  if (plant_source > 0) controller.PairWithPlant(plant_source);
  controller.CheckDigests(digest_check);
  handlers.tick_on_state = !lockstep && config.tick_on_state;
  const int capacity = lockstep ? apps::kLockstepQueueCapacity : kQueueCapacity;
  lc.subscribe(config.channels.state, &Handlers::OnState, &handlers)->setQueueCapacity(capacity);
  lc.subscribe(config.channels.setpoint, &Handlers::OnSetpoint, &handlers)->setQueueCapacity(capacity);
  lc.subscribe(config.channels.thrust, &Handlers::OnThrust, &handlers)->setQueueCapacity(capacity);
  apps::SetUpRealtimeScheduling(kName, config.realtime, config.priority, quiet);
  apps::PinToCpu(kName, config.cpu, quiet);
  apps::LockMemory(kName, config.realtime, quiet);
  if (!quiet)
    std::fprintf(stderr,
                 "%s: %s, %s switching, at %g Hz%s, tilt %g s, on %s (state %s, set point %s -> thrust %s, status %s)%s\n",
                 kName, LawInfoOf(config.controller.law).display,
                 PolicyInfoOf(config.controller.policy.kind).name, config.rate,
                 config.tick_on_state && !lockstep ? " (ticking on each state)" : "", config.controller.tilt_duration, config.lcm_url.c_str(), config.channels.state.c_str(),
                 config.channels.setpoint.c_str(), config.channels.thrust.c_str(), config.channels.status.c_str(),
                 config.signing.enabled() ? ", signed" : "");

  if (lockstep) apps::RunTriggered(lc);  // ticks come with the states
  else if (config.tick_on_state)
    apps::RunStateTriggered(lc, handlers.last_tick_ns, static_cast<std::int64_t>(1e9 / config.rate),
                            static_cast<std::int64_t>(1.5e9 / config.rate), static_cast<std::int64_t>(config.spin_us * 1e3),
                            [&](std::int64_t now_ns) { handlers.TickNow(now_ns, true); });
  else apps::RunFixedRate(lc, config.rate, [&](const apps::TickTiming& timing) {
    const std::int64_t start = apps::MonotonicNanos();
    const msgs::thrust_command_t& command = controller.Tick(timing.now_us);
    const double compute_us = static_cast<double>(apps::MonotonicNanos() - start) / 1e3;
    Publish(controller, lc, config.channels.thrust, command);
    controller.RecordTiming(timing.period_error_us, compute_us, timing.missed_deadlines);
    PublishAfterTick(controller, lc, config.channels, timing.now_us);
  }, config.spin_us);

  // Stopped by a signal: leave the thrusters off.
  const std::int64_t now = handlers.Now();
  Publish(controller, lc, config.channels.thrust, controller.StopCommand(now));
  const msgs::controller_status_t status = controller.Status(now);
  Publish(controller, lc, config.channels.status, status);
  if (lockstep && handlers.mismatch_said) return 1;  // said above
  if (handlers.out_of_step_states > 0) {
    std::fprintf(stderr,
                 "%s: error: foreign traffic on %s: %lld state(s) out of step in lockstep (not later than the "
                 "last, or not the paired plant's); a lockstep run takes no other sender: stopped after %lld ticks\n",
                 kName, config.channels.state.c_str(), static_cast<long long>(handlers.out_of_step_states),
                 static_cast<long long>(status.ticks));
    return 1;
  }
  if (!g_publish_failure.empty()) {
    std::fprintf(stderr, "%s: error: LCM could not publish on %s (%s): stopped after %lld ticks\n", kName,
                 g_publish_failure.c_str(), config.lcm_url.c_str(), static_cast<long long>(status.ticks));
    return 1;
  }
  if (!quiet) {
    std::fprintf(stderr, "%s: stopped after %lld ticks, zero thrust sent\n", kName, static_cast<long long>(status.ticks));
    if (config.signing.enabled())
      apps::PrintSignatureRefusals(kName, {0, status.unsigned_messages, status.bad_signatures,
                                           status.replayed_messages, status.old_messages});
  }
  return 0;
}
