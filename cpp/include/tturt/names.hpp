// The one registry of names and defaults that every tool spells the same way: control
// laws, switching functions, switching policies (policy.hpp holds their options), LCM
// channels and URLs. Python reads these through the bindings (tturt._core.NAMES).
#pragma once

#include <string>
#include <vector>

#include "tturt/serialize.hpp"

namespace tturt::names {

/// The registry's law names, in its order (law.cpp's Laws()).
const std::vector<EnumName>& ControlLaws();
/// "sigmoid", "sign", "saturation".
const std::vector<EnumName>& SwitchingFunctions();
/// "least-squares", "unharmful" (allocator.hpp).
const std::vector<EnumName>& TiltAllocations();
/// The registry's policy names, in its order (policy.hpp).
const std::vector<EnumName>& SwitchingPolicyNames();

/// The vehicle's LCM URL: what tturt-controller uses unless told otherwise (ttl=0: this host).
constexpr const char* kVehicleUrl = "udpm://239.255.76.67:7667?ttl=0";
/// tturt-sim's default: off the vehicle's port, so that a simulator started by mistake on
/// a vehicle computer never feeds the real controller.
constexpr const char* kSimulatorUrl = "udpm://239.255.76.67:7668?ttl=0";
/// The SIL's private ports: each run picks a free one in [first, last].
constexpr int kSilFirstPort = 7700;
constexpr int kSilLastPort = 8699;

/// Default LCM channel names.
constexpr const char* kStateChannel = "TTURT_STATE";
constexpr const char* kSetpointChannel = "TTURT_SETPOINT";
constexpr const char* kThrustChannel = "TTURT_THRUST";
constexpr const char* kStatusChannel = "TTURT_STATUS";
/// The predictive policy's rollouts (a debug channel: published only when asked for).
constexpr const char* kRolloutsChannel = "TTURT_ROLLOUTS";

/// LCM's longest channel name (LCM_MAX_CHANNEL_NAME_LENGTH): a longer one is not sent.
constexpr std::size_t kMaxChannelLength = 63;
/// What a channel name may hold: letters, digits, '_', '-' and '/'. LCM subscribes by
/// regular expression, so a metacharacter ('.', '(', '[', '*', ...) would subscribe to
/// other channels, or (an unbalanced '(') crash the subscriber.
constexpr const char* kChannelCharacters = "A-Z a-z 0-9 _ - /";

/// Throws std::invalid_argument naming `field` unless `name` is 1 to kMaxChannelLength
/// characters of kChannelCharacters.
void CheckChannel(const std::string& field, const std::string& name);

}  // namespace tturt::names
