#include "lcdr/launch/hosts.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cctype>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "lcdr/config/config.h"
#include "lcdr/launch/manifest.h"

namespace lcdr::launch {
namespace {

bool isIpv4(const std::string& text) {
  in_addr addr{};
  return ::inet_pton(AF_INET, text.c_str(), &addr) == 1;
}

bool isRole(const std::string& role) {
  if (role.empty() || role.size() > 32 || !(role[0] >= 'a' && role[0] <= 'z')) return false;
  for (const char c : role)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

bool isWord(const std::string& text, std::size_t max) {
  if (text.empty() || text.size() > max) return false;
  for (const char c : text)
    if (c <= ' ' || c > '~') return false;
  return true;
}

std::string shownNode(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing (null)";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  return node.IsSequence() ? "a list" : "a map";
}

class HostsParser {
 public:
  explicit HostsParser(std::string source) : source_(std::move(source)) {}

  HostsFile parse(const std::string& text) {
    YAML::Node root;
    try {
      root = YAML::Load(text);
    } catch (const YAML::ParserException& e) {
      throw ManifestError(source_ + ":" + std::to_string(e.mark.line + 1) + ": invalid YAML: " + e.msg);
    }
    if (!root.IsMap()) fail(root, "the deployment file", "must be a map with lcm_url and hosts, got " + shownNode(root));
    keys(root, "", {"description", "lcm_url", "cable_model", "hosts"});
    HostsFile f;
    f.source = source_;
    if (root["cable_model"]) {
      f.cable_model = scalar(root, "cable_model", "");
      if (f.cable_model != "ideal" && f.cable_model != "elastic")
        fail(root["cable_model"], "cable_model", "must be ideal or elastic, got '" + f.cable_model + "'");
    }
    f.lcm_url = scalar(root, "lcm_url", "");
    if (f.lcm_url.find("://") == std::string::npos)
      fail(root["lcm_url"], "lcm_url", "must be an LCM URL such as \"udpm://239.255.76.67:7667?ttl=1\", got '" +
                                           f.lcm_url + "'");
    const YAML::Node hosts = root["hosts"];
    if (!hosts || !hosts.IsSequence() || hosts.size() == 0)
      fail(hosts ? hosts : root, "hosts", "must be a non-empty list of hosts (role, hostname, interface, address), got " +
                                              shownNode(hosts));
    std::set<std::string> roles, names;
    for (std::size_t i = 0; i < hosts.size(); ++i) {
      const std::string where = "hosts[" + std::to_string(i) + "]";
      const YAML::Node h = hosts[i];
      if (!h.IsMap()) fail(h, where, "must be a map with role, hostname, interface, address, got " + shownNode(h));
      keys(h, where, {"role", "hostname", "interface", "address", "lcm"});
      HostEntry e;
      e.role = scalar(h, "role", where);
      if (!isRole(e.role)) fail(h["role"], where + ".role", "must be [a-z][a-z0-9_]* (at most 32), got '" + e.role + "'");
      if (!roles.insert(e.role).second) fail(h["role"], where + ".role", "'" + e.role + "' appears twice");
      e.hostname = scalar(h, "hostname", where);
      if (!isWord(e.hostname, 255))
        fail(h["hostname"], where + ".hostname", "must be a host name (what `hostname` prints there), got '" +
                                                     e.hostname + "'");
      if (!names.insert(e.hostname).second)
        fail(h["hostname"], where + ".hostname", "'" + e.hostname + "' appears twice: every host needs its own name "
                                                                    "(HEARTBEAT tells hosts apart by it)");
      e.interface = scalar(h, "interface", where);
      if (!isWord(e.interface, IFNAMSIZ - 1))
        fail(h["interface"], where + ".interface", "must be an interface name such as eth0, got '" + e.interface + "'");
      e.address = scalar(h, "address", where);
      if (!isIpv4(e.address))
        fail(h["address"], where + ".address", "must be an IPv4 address such as 192.168.10.2, got '" + e.address + "'");
      if (h["lcm"]) {
        const std::string lcm = scalar(h, "lcm", where);
        if (lcm != "true" && lcm != "false")
          fail(h["lcm"], where + ".lcm", "must be true or false, got '" + lcm + "'");
        e.lcm = lcm == "true";
      }
      f.hosts.push_back(std::move(e));
    }
    return f;
  }

 private:
  [[noreturn]] void fail(const YAML::Node& node, const std::string& key, const std::string& what) const {
    std::string where = source_;
    if (node.IsDefined() && node.Mark().line >= 0) where += ":" + std::to_string(node.Mark().line + 1);
    throw ManifestError(where + ": " + key + " " + what);
  }

  void keys(const YAML::Node& map, const std::string& parent, const std::set<std::string>& allowed) const {
    std::set<std::string> seen;
    for (const auto& kv : map) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      const std::string full = parent.empty() ? key : parent + "." + key;
      if (allowed.count(key) == 0) {
        std::string list;
        for (const auto& k : allowed) list += (list.empty() ? "" : ", ") + k;
        fail(kv.first, full, "is not a known key; valid keys: " + list);
      }
      if (!seen.insert(key).second) fail(kv.first, full, "appears twice");
    }
  }

  std::string scalar(const YAML::Node& map, const std::string& key, const std::string& parent) const {
    const std::string full = parent.empty() ? key : parent + "." + key;
    const YAML::Node node = map[key];
    if (!node) fail(map, full, "is missing");
    if (!node.IsScalar()) fail(node, full, "must be a string, got " + shownNode(node));
    return node.Scalar();
  }

  std::string source_;
};

std::string upper(std::string s) {
  for (auto& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

const HostEntry* HostsFile::find(const std::string& role) const {
  for (const auto& h : hosts)
    if (h.role == role) return &h;
  return nullptr;
}

int HostsFile::lcmHostCount() const {
  int n = 0;
  for (const auto& h : hosts) n += h.lcm ? 1 : 0;
  return n;
}

std::string HostsFile::roles() const {
  std::string out;
  for (const auto& h : hosts) out += (out.empty() ? "" : ", ") + h.role;
  return out;
}

HostsFile parseHostsFile(const std::string& yaml_text, const std::string& source) {
  return HostsParser(source).parse(yaml_text);
}

HostsFile loadHostsFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ManifestError(path + ": cannot read the deployment file: " + std::strerror(errno));
  std::stringstream text;
  text << in.rdbuf();
  return parseHostsFile(text.str(), path);
}

std::map<std::string, std::string> hostVariables(const HostsFile& hosts, const std::string& role) {
  const HostEntry* own = hosts.find(role);
  if (own == nullptr)
    throw ManifestError(hosts.source + ": has no host of role '" + role + "'; its roles: " + hosts.roles());
  std::map<std::string, std::string> v{{"HOST_ROLE", own->role},
                                       {"HOST_NAME", own->hostname},
                                       {"HOST_INTERFACE", own->interface},
                                       {"HOST_ADDRESS", own->address}};
  for (const auto& h : hosts.hosts) v["ADDRESS_" + upper(h.role)] = h.address;
  if (!hosts.cable_model.empty()) v["CABLE_MODEL"] = hosts.cable_model;
  return v;
}

std::optional<UdpmUrl> parseUdpmUrl(const std::string& url) {
  const std::string scheme = "udpm://";
  if (url.compare(0, scheme.size(), scheme) != 0) return std::nullopt;
  UdpmUrl u;
  const std::string rest = url.substr(scheme.size());
  const auto q = rest.find('?');
  const std::string hostport = rest.substr(0, q);
  const auto colon = hostport.find(':');
  u.group = hostport.substr(0, colon);
  if (!u.group.empty() && !isIpv4(u.group))
    throw ManifestError("LCM URL '" + url + "': '" + u.group + "' is not an IPv4 multicast address");
  if (u.group.empty()) u.group = "239.255.76.67";
  in_addr a{};
  ::inet_pton(AF_INET, u.group.c_str(), &a);
  if ((ntohl(a.s_addr) >> 28) != 0xE)
    throw ManifestError("LCM URL '" + url + "': " + u.group + " is not a multicast address (224.0.0.0/4)");
  if (colon != std::string::npos) {
    const std::string port = hostport.substr(colon + 1);
    char* end = nullptr;
    const long p = std::strtol(port.c_str(), &end, 10);
    if (port.empty() || *end != 0 || p < 1 || p > 65535)
      throw ManifestError("LCM URL '" + url + "': port '" + port + "' is not 1..65535");
    u.port = static_cast<int>(p);
  }
  if (q != std::string::npos) {
    std::stringstream opts(rest.substr(q + 1));
    std::string opt;
    while (std::getline(opts, opt, '&')) {
      if (opt.rfind("ttl=", 0) != 0) continue;
      const std::string value = opt.substr(4);
      char* end = nullptr;
      const long t = std::strtol(value.c_str(), &end, 10);
      if (value.empty() || *end != 0 || t < 0 || t > 255)
        throw ManifestError("LCM URL '" + url + "': ttl '" + value + "' is not 0..255");
      u.ttl = static_cast<int>(t);
    }
  }
  return u;
}

std::string UrlCheck::describe() const {
  std::string out;
  for (const auto& e : errors) out += "error: " + e + "\n";
  for (const auto& w : warnings) out += "warning: " + w + "\n";
  return out;
}

UrlCheck checkUrlForHosts(const std::string& url, int host_count) {
  UrlCheck c;
  if (host_count <= 1) return c;
  const std::string hosts = std::to_string(host_count) + " hosts";
  if (url.rfind("memq://", 0) == 0) {
    c.errors.push_back("LCM URL '" + url + "' is in-process (memq://), but the deployment has " + hosts +
                       "; use udpm://GROUP:PORT?ttl=1 (one LAN) or tcpq://HOST:PORT (docs/multihost.md)");
    return c;
  }
  const auto u = parseUdpmUrl(url);
  if (u && u->ttl == 0)
    c.errors.push_back("LCM URL '" + url + "' has ttl=0: its messages never leave this host, but the deployment has " +
                       hosts + "; set ttl=1 (one LAN, no router between the hosts), e.g. udpm://" + u->group + ":" +
                       std::to_string(u->port) + "?ttl=1, in the deployment file's lcm_url or with --lcm-url");
  return c;
}

MulticastRoute multicastRoute(const std::string& group, int port) {
  MulticastRoute r;
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    r.error = std::string("socket: ") + std::strerror(errno);
    return r;
  }
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(static_cast<std::uint16_t>(port));
  ::inet_pton(AF_INET, group.c_str(), &to.sin_addr);
  // connect() on UDP sends nothing: it asks the kernel for the route and the source address.
  if (::connect(fd, reinterpret_cast<sockaddr*>(&to), sizeof to) != 0) {
    r.error = std::strerror(errno);
    ::close(fd);
    return r;
  }
  sockaddr_in self{};
  socklen_t len = sizeof self;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&self), &len);
  ::close(fd);
  char text[INET_ADDRSTRLEN] = {};
  ::inet_ntop(AF_INET, &self.sin_addr, text, sizeof text);
  r.source = text;
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) == 0) {
    for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
      if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
      if (reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr == self.sin_addr.s_addr) {
        r.interface = i->ifa_name;
        break;
      }
    }
    ::freeifaddrs(list);
  }
  if (r.interface.empty()) r.interface = "?";   // a route exists; its interface has no IPv4 address
  return r;
}

std::string interfaceProblem(const std::string& name) {
  ifaddrs* list = nullptr;
  if (::getifaddrs(&list) != 0) return std::string("getifaddrs: ") + std::strerror(errno);
  unsigned flags = 0;
  bool found = false;
  for (ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (name == i->ifa_name) {
      found = true;
      flags |= i->ifa_flags;
    }
  }
  ::freeifaddrs(list);
  if (!found) return "there is no interface '" + name + "' on this host (see `ip -br link`)";
  if ((flags & IFF_UP) == 0) return "interface '" + name + "' is down (ip link set " + name + " up)";
  if ((flags & IFF_MULTICAST) == 0)
    return "interface '" + name + "' cannot multicast (ip link set " + name + " multicast on)";
  return "";
}

UrlCheck checkMulticastRoute(const std::string& url, int host_count, const std::string& interface) {
  UrlCheck c;
  const auto u = parseUdpmUrl(url);
  if (!u) return c;
  const std::string dev = interface.empty() ? (host_count > 1 ? "IFACE" : "lo") : interface;
  if (!interface.empty()) {
    const std::string problem = interfaceProblem(interface);
    if (!problem.empty()) c.errors.push_back("the deployment file's interface for this host: " + problem);
  }
  const MulticastRoute r = multicastRoute(u->group, u->port);
  if (!r.error.empty()) {
    c.errors.push_back("multicast cannot leave this host: no route to the LCM group " + u->group + " (" + r.error +
                       "); add one with `ip route add 224.0.0.0/4 dev " + dev + "`" +
                       (host_count > 1 ? std::string(" (the LAN interface; lo never reaches another host)")
                                       : std::string(" (lo: this host only, with ttl=0)")));
    return c;
  }
  if (host_count > 1 && r.interface == "lo") {
    c.errors.push_back("multicast to the LCM group " + u->group + " is routed via lo, so it never reaches the other " +
                       std::to_string(host_count - 1) + " host(s); route it via the LAN interface: `ip route replace " +
                       "224.0.0.0/4 dev " + dev + "`");
  } else if (!interface.empty() && r.interface != interface && r.interface != "?") {
    c.errors.push_back("multicast to the LCM group " + u->group + " leaves on '" + r.interface +
                       "', not on the deployment file's interface '" + interface + "'; `ip route replace 224.0.0.0/4 dev " +
                       interface + "`");
  }
  return c;
}

namespace {

std::string programName(const ProcessSpec& p) {
  const std::string& path = p.argv.empty() ? std::string() : p.argv[0];
  const auto slash = path.rfind('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

// The value of `--name VALUE` or `--name=VALUE` in argv, "" if absent.
std::string optionValue(const std::vector<std::string>& argv, const std::string& name) {
  for (std::size_t i = 1; i < argv.size(); ++i) {
    if (argv[i] == name && i + 1 < argv.size()) return argv[i + 1];
    if (argv[i].rfind(name + "=", 0) == 0) return argv[i].substr(name.size() + 1);
  }
  return "";
}

}  // namespace

std::string effectiveCableModel(const ProcessSpec& process, const std::string& default_config) {
  const std::string program = programName(process);
  if (program != "lcdr-sim" && program != "lcdr-estimator") return "";
  const std::string flag = optionValue(process.argv, "--cable-model");
  if (!flag.empty()) return flag;
  std::string config_path = optionValue(process.argv, "--config");
  if (config_path.empty()) config_path = default_config;
  try {
    const config::LcdrConfig c = config::loadConfig(config_path);
    if (program == "lcdr-sim") return config::toString(c.sim.cable_model);
    return c.estimator.compensate_stretch ? "elastic" : "ideal";
  } catch (const config::ConfigError& e) {
    throw ManifestError("'" + process.name + "': cannot tell its cable model: " + e.what());
  }
}

std::vector<std::string> cableModelProblems(const Deployment& deployment, const std::string& expected,
                                            const std::string& default_config) {
  std::vector<std::string> out;
  const ProcessSpec* sim = nullptr;
  const ProcessSpec* estimator = nullptr;
  std::string sim_model, estimator_model;
  for (const auto& p : deployment.processes) {
    const std::string model = effectiveCableModel(p, default_config);
    if (model.empty()) continue;
    if (programName(p) == "lcdr-sim") {
      sim = &p;
      sim_model = model;
    } else {
      estimator = &p;
      estimator_model = model;
    }
  }
  auto what = [](const std::string& model) {
    return model == "elastic" ? std::string("elastic (it compensates cable stretch)")
                              : std::string("ideal (no stretch compensation)");
  };
  if (sim && estimator && sim_model != estimator_model) {
    out.push_back("the simulator '" + sim->name + "' runs " + sim_model + " cables but the estimator '" +
                  estimator->name + "' assumes " + what(estimator_model) +
                  "; give both the same --cable-model (the manifests' ${CABLE_MODEL}; with no flag they read "
                  "sim.cable_model and estimator.compensate_stretch of the config, which must then agree)");
  }
  if (!expected.empty()) {
    if (sim && sim_model != expected)
      out.push_back("the simulator '" + sim->name + "' runs " + sim_model + " cables but the deployment file says "
                    "cable_model: " + expected + "; pass --cable-model ${CABLE_MODEL}");
    if (estimator && estimator_model != expected)
      out.push_back("the estimator '" + estimator->name + "' assumes " + what(estimator_model) +
                    " but the deployment file says cable_model: " + expected + "; pass --cable-model ${CABLE_MODEL}");
  }
  return out;
}

}  // namespace lcdr::launch
