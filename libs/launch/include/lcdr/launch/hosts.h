// Several hosts, one deployment: the shared deployment file (deploy/deployment.yaml) that
// names the hosts, their LAN interfaces and addresses and the LCM URL, and the start-up
// checks of that URL (docs/multihost.md).
//
// The deployment file:
//   lcm_url: "udpm://239.255.76.67:7667?ttl=1"   # required; ttl >= 1 with more than one LCM host
//   cable_model: elastic                          # optional: ${CABLE_MODEL} of every host's manifest,
//                                                 # so that the sim and the estimator agree
//   hosts:                                        # required, at least one
//     - role: robot                               # required, unique; [a-z][a-z0-9_]*; the manifest's `host:`
//       hostname: robot-pc                        # required: gethostname() there, HEARTBEAT.host
//       interface: eth0                           # required: the interface LCM multicast uses there
//       address: 192.168.10.1                     # required: its IPv4 address on that interface (DDS)
//       lcm: true                                 # optional (default true): on the LCM bus; false for a
//                                                 # DDS-only host (a supervisor): not counted, not expected
//
// A per-host manifest names the file and its own role (`deployment:`, `host:`); the launcher
// then takes the LCM URL from the file (unless the manifest has one) and defines the variables
// of hostVariables() for the manifest.
#pragma once

#include <optional>
#include <string>
#include <vector>
#include <map>

namespace lcdr::launch {

struct HostEntry {
  std::string role;
  std::string hostname;
  std::string interface;
  std::string address;
  bool lcm = true;
};

struct HostsFile {
  std::string source;
  std::string lcm_url;
  std::string cable_model;   ///< "ideal", "elastic" or "" (not set)
  std::vector<HostEntry> hosts;
  /// The hosts on the LCM bus (lcm: true).
  int lcmHostCount() const;
  /// The host of `role`, nullptr if none.
  const HostEntry* find(const std::string& role) const;
  /// "robot, control, supervisor".
  std::string roles() const;
};

/// Parses and validates a deployment file; throws ManifestError naming the file, line, key and value.
HostsFile parseHostsFile(const std::string& yaml_text, const std::string& source = "<deployment>");
HostsFile loadHostsFile(const std::string& path);

/// The variables a per-host manifest may use: HOST_ROLE, HOST_NAME, HOST_INTERFACE,
/// HOST_ADDRESS of the host of `role`, ADDRESS_<ROLE> (upper case) of every host, and
/// CABLE_MODEL if the file sets cable_model. Throws
/// ManifestError if `role` is not in the file.
std::map<std::string, std::string> hostVariables(const HostsFile& hosts, const std::string& role);

/// A udpm:// URL's parts (LCM 1.3.1 defaults: port 7667, ttl 0).
struct UdpmUrl {
  std::string group;
  int port = 7667;
  int ttl = 0;
};
/// nullopt if `url` is not udpm://; throws ManifestError if it is but cannot be read.
std::optional<UdpmUrl> parseUdpmUrl(const std::string& url);

/// What a start-up check found: errors refuse the start, warnings are printed.
struct UrlCheck {
  std::vector<std::string> errors;
  std::vector<std::string> warnings;
  bool ok() const { return errors.empty(); }
  /// Every error and warning, one per line, "error: ..." / "warning: ...".
  std::string describe() const;
};

/// The URL against the number of hosts of the deployment (no system calls): ttl=0 with more
/// than one host is an error naming the fix (?ttl=1); memq:// (in-process) with more than
/// one host too; file:// is accepted (playback). tcpq:// is accepted.
UrlCheck checkUrlForHosts(const std::string& url, int host_count);

/// How this host would send to a multicast group: the kernel's route, seen through a UDP
/// socket connected to it. `interface` is "" if no route exists (`error` says why).
struct MulticastRoute {
  std::string interface;    ///< the interface the group's packets leave on ("lo" stays on the host)
  std::string source;       ///< the source address the kernel picked
  std::string error;        ///< "" if a route exists
};
MulticastRoute multicastRoute(const std::string& group, int port);

/// The interface named `name` on this host: exists, is up, can multicast. "" if fine, else why.
std::string interfaceProblem(const std::string& name);

/// The host's side of a udpm:// URL: a route for the group exists (else the error names the
/// `ip route add 224.0.0.0/4 dev IFACE` that fixes it), with more than one host the route does
/// not leave on lo, and it leaves on `interface` (the deployment file's) when one is named.
/// Nothing is checked for other schemes.
UrlCheck checkMulticastRoute(const std::string& url, int host_count, const std::string& interface);

struct ProcessSpec;
struct Deployment;

/// The cable model a resolved lcdr-sim or lcdr-estimator will use, "ideal" or "elastic": its
/// --cable-model, else what its --config file (else `default_config`) says (sim.cable_model;
/// estimator.compensate_stretch: true = elastic). "" for other programs. Throws ManifestError
/// if the config cannot be read.
std::string effectiveCableModel(const ProcessSpec& process, const std::string& default_config);

/// The start-up check of the cable model: the sim and the estimator of `deployment` must agree,
/// and agree with `expected` (the deployment file's cable_model, "" = not set): an estimator
/// that compensates stretch on ideal cables loses the platform (every estimate LOST), one that
/// does not on elastic cables is off by the stretch. One error per disagreement, naming the fix.
std::vector<std::string> cableModelProblems(const Deployment& deployment, const std::string& expected,
                                            const std::string& default_config);

}  // namespace lcdr::launch
