// tturt-controller: the switching PD / PD-SMC in a fixed-rate loop over LCM.
// Subscribes to the state and set point channels, publishes thrust every tick and
// status at the status rate; on SIGINT/SIGTERM publishes an all-zero thrust and exits 0.
#include <cstdio>
#include <exception>
#include <string>

#include "args.hpp"
#include "realtime_loop.hpp"
#include "tturt/node/config.hpp"
#include "tturt/node/controller_node.hpp"

namespace {

constexpr const char* kName = "tturt-controller";

constexpr const char* kUsage =
    "usage: tturt-controller [--config FILE] [--lcm-url URL] [--rate HZ] [--controller pd|pdsmc]\n"
    "                        [--tilt-duration S] [--no-realtime] [--print-config] [--quiet]\n"
    "  --config FILE      TOML configuration (see config/controller.toml); defaults otherwise\n"
    "  --lcm-url URL      overrides [lcm] url (default udpm://239.255.76.67:7667?ttl=0)\n"
    "  --rate HZ          overrides [loop] rate (1..2000 Hz)\n"
    "  --controller LAW   overrides [controller] law\n"
    "  --tilt-duration S  overrides [controller] tilt_duration\n"
    "  --no-realtime      do not ask for SCHED_FIFO and locked memory\n"
    "  --print-config     print the effective configuration as TOML and exit\n"
    "  --stop-with-parent stop (zero thrust, exit) when the starting process dies\n";

struct Handlers {
  tturt::node::ControllerNode* node;
  void OnState(const lcm::ReceiveBuffer* buffer, const std::string&) {
    node->OnStatePacket(buffer->data, buffer->data_size, tturt::apps::MonotonicMicros());
  }
  void OnSetpoint(const lcm::ReceiveBuffer* buffer, const std::string&) {
    node->OnSetpointPacket(buffer->data, buffer->data_size, tturt::apps::MonotonicMicros());
  }
};

tturt::node::ControllerNodeConfig ReadConfig(const tturt::apps::Args& args) {
  using tturt::node::ControllerNodeConfig;
  ControllerNodeConfig config = args.has("config") ? tturt::node::LoadControllerConfig(args.str("config"))
                                                   : ControllerNodeConfig{};
  if (args.has("lcm-url")) config.lcm_url = args.str("lcm-url");
  if (args.has("rate")) config.rate = args.number("rate");
  if (args.has("tilt-duration")) config.controller.tilt_duration = args.number("tilt-duration");
  if (args.has("controller")) {
    const std::string law = args.str("controller");
    if (law == "pd") config.controller.law = tturt::ControlLaw::kPD;
    else if (law == "pdsmc") config.controller.law = tturt::ControlLaw::kPDSMC;
    else throw std::invalid_argument("--controller: expected pd or pdsmc, got '" + law + "'");
  }
  if (args.has("no-realtime")) config.realtime = false;
  config.Validate();
  return config;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace tturt;
  node::ControllerNodeConfig config;
  bool quiet = false, stop_with_parent = false;
  try {
    const apps::Args args(argc, argv,
                          {{"config", 1}, {"lcm-url", 1}, {"rate", 1}, {"controller", 1}, {"tilt-duration", 1},
                           {"no-realtime", 0}, {"print-config", 0}, {"quiet", 0}, {"stop-with-parent", 0}, {"help", 0}});
    if (args.has("help")) {
      std::fputs(kUsage, stdout);
      return 0;
    }
    config = ReadConfig(args);
    quiet = args.has("quiet");
    stop_with_parent = args.has("stop-with-parent");
    if (args.has("print-config")) {
      std::fputs(node::FormatControllerConfig(config).c_str(), stdout);
      return 0;
    }
  } catch (const node::ConfigError& e) {
    std::fprintf(stderr, "%s: config error: %s\n", kName, e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n%s", kName, e.what(), kUsage);
    return 2;
  }

  apps::InstallStopHandlers();
  if (stop_with_parent && !apps::StopWithParent()) return 0;
  apps::SetUpRealtimeScheduling(kName, config.realtime, config.priority, quiet);
  lcm::LCM lc(config.lcm_url);
  if (!apps::OpenLcm(lc, kName, config.lcm_url)) return 2;
  node::ControllerNode controller(config);
  Handlers handlers{&controller};
  lc.subscribe(config.channels.state, &Handlers::OnState, &handlers);
  lc.subscribe(config.channels.setpoint, &Handlers::OnSetpoint, &handlers);
  apps::LockMemory(kName, config.realtime, quiet);
  if (!quiet)
    std::fprintf(stderr, "%s: %s at %g Hz, tilt %g s, on %s (state %s, set point %s -> thrust %s, status %s)\n",
                 kName, config.controller.law == ControlLaw::kPD ? "PD" : "PD-SMC", config.rate,
                 config.controller.tilt_duration, config.lcm_url.c_str(), config.channels.state.c_str(),
                 config.channels.setpoint.c_str(), config.channels.thrust.c_str(), config.channels.status.c_str());

  apps::RunFixedRate(lc, config.rate, [&](const apps::TickTiming& timing) {
    const std::int64_t start = apps::MonotonicNanos();
    const msgs::thrust_command_t& command = controller.Tick(timing.now_us);
    const double compute_us = static_cast<double>(apps::MonotonicNanos() - start) / 1e3;
    lc.publish(config.channels.thrust, &command);
    controller.RecordTiming(timing.period_error_us, compute_us, timing.missed_deadlines);
    if (controller.StatusDue()) {
      const msgs::controller_status_t status = controller.Status(timing.now_us);
      lc.publish(config.channels.status, &status);
    }
  });

  // Stopped by a signal: leave the thrusters off.
  const std::int64_t now = apps::MonotonicMicros();
  const msgs::thrust_command_t stop = controller.StopCommand(now);
  lc.publish(config.channels.thrust, &stop);
  const msgs::controller_status_t status = controller.Status(now);
  lc.publish(config.channels.status, &status);
  if (!quiet) std::fprintf(stderr, "%s: stopped after %lld ticks, zero thrust sent\n", kName,
                           static_cast<long long>(status.ticks));
  return 0;
}
