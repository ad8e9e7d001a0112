// The one hand-written translation unit with Fast DDS (2.9, DDS API) in it; see dds_endpoint.h.
#include "lcdr/dds_bridge/dds_endpoint.h"

#include <arpa/inet.h>

#include <sstream>
#include <stdexcept>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>

#include "lcdr_dds.h"
#include "lcdr_ddsPubSubTypes.h"

namespace lcdr::dds_bridge {
namespace dds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
namespace {

// ---- conversions between the generated types and logic.h's plain structs -------------------

lcdr_msgs::msg::Vector3 toDds(const Eigen::Vector3d& v) {
  lcdr_msgs::msg::Vector3 out;
  out.x(v.x());
  out.y(v.y());
  out.z(v.z());
  return out;
}

Eigen::Vector3d fromDds(const lcdr_msgs::msg::Vector3& v) { return {v.x(), v.y(), v.z()}; }

lcdr_msgs::msg::State toDds(const StateSample& s) {
  lcdr_msgs::msg::State m;
  m.utime(s.utime);
  m.seq(s.seq);
  m.controller_fresh(s.controller_fresh);
  m.mode(s.mode);
  m.mode_reason(s.mode_reason);
  m.trajectory_id(s.trajectory_id);
  m.desired_position(toDds(s.desired_position));
  m.tracking_error(toDds(s.tracking_error));
  m.min_tension(s.min_tension);
  m.max_tension(s.max_tension);
  m.solve_status(s.solve_status);
  m.estimate_fresh(s.estimate_fresh);
  m.estimator_health(s.estimator_health);
  m.estimated_position(toDds(s.estimated_position));
  m.estimated_velocity(toDds(s.estimated_velocity));
  m.sensor_utime(s.sensor_utime);
  m.planner_request_id(s.planner_request_id);
  m.planner_status(s.planner_status);
  m.planner_progress(s.planner_progress);
  return m;
}

StateSample fromDds(const lcdr_msgs::msg::State& m) {
  StateSample s;
  s.utime = m.utime();
  s.seq = m.seq();
  s.controller_fresh = m.controller_fresh();
  s.mode = m.mode();
  s.mode_reason = m.mode_reason();
  s.trajectory_id = m.trajectory_id();
  s.desired_position = fromDds(m.desired_position());
  s.tracking_error = fromDds(m.tracking_error());
  s.min_tension = m.min_tension();
  s.max_tension = m.max_tension();
  s.solve_status = m.solve_status();
  s.estimate_fresh = m.estimate_fresh();
  s.estimator_health = m.estimator_health();
  s.estimated_position = fromDds(m.estimated_position());
  s.estimated_velocity = fromDds(m.estimated_velocity());
  s.sensor_utime = m.sensor_utime();
  s.planner_request_id = m.planner_request_id();
  s.planner_status = m.planner_status();
  s.planner_progress = m.planner_progress();
  return s;
}

lcdr_msgs::msg::Health toDds(const HealthSample& h) {
  lcdr_msgs::msg::Health m;
  m.utime(h.utime);
  m.seq(h.seq);
  for (const ProcessHealthSample& p : h.processes) {
    lcdr_msgs::msg::ProcessHealth q;
    q.name(p.name);
    q.pid(p.pid);
    q.heartbeat_state(p.heartbeat_state);
    q.age_s(p.age_s);
    q.last_error(p.last_error);
    m.processes().push_back(q);
  }
  return m;
}

HealthSample fromDds(const lcdr_msgs::msg::Health& m) {
  HealthSample h;
  h.utime = m.utime();
  h.seq = m.seq();
  for (const auto& q : m.processes()) {
    h.processes.push_back({q.name(), q.pid(), q.heartbeat_state(), q.age_s(), q.last_error()});
  }
  return h;
}

lcdr_msgs::msg::Ack toDds(const AckSample& a) {
  lcdr_msgs::msg::Ack m;
  m.utime(a.utime);
  m.request_id(a.request_id);
  m.command(a.command);
  m.result(a.result);
  m.reason(a.reason);
  return m;
}

AckSample fromDds(const lcdr_msgs::msg::Ack& m) {
  return {m.utime(), m.request_id(), m.command(), m.result(), m.reason()};
}

lcdr_msgs::msg::Mission toDds(const MissionCommand& c) {
  lcdr_msgs::msg::Mission m;
  m.request_id(c.request.request_id);
  m.kind(static_cast<std::uint8_t>(c.kind));
  m.target(toDds(c.request.target_O));
  m.center(toDds(c.request.center_O));
  m.radius(c.request.radius_m);
  m.duration(c.request.duration_s);
  for (const auto& w : c.request.waypoints_O) m.waypoints().push_back(toDds(w));
  m.max_speed(c.request.max_speed_mps);
  m.requester(c.requester);
  return m;
}

MissionCommand fromDds(const lcdr_msgs::msg::Mission& m) {
  MissionCommand c;
  c.kind = m.kind();
  c.request.request_id = m.request_id();
  if (c.kind >= 1 && c.kind <= 4) c.request.kind = static_cast<planning::MissionKind>(c.kind);
  c.request.target_O = fromDds(m.target());
  c.request.center_O = fromDds(m.center());
  c.request.radius_m = m.radius();
  c.request.duration_s = m.duration();
  // Bounded here already so that a flood of points costs nothing downstream; validateMission
  // reports the count against planner.max_waypoints.
  const std::size_t n = std::min<std::size_t>(m.waypoints().size(), 100000);
  for (std::size_t i = 0; i < n; ++i) c.request.waypoints_O.push_back(fromDds(m.waypoints()[i]));
  c.request.max_speed_mps = m.max_speed();
  c.requester = m.requester();
  return c;
}

lcdr_msgs::msg::ModeRequest toDds(const ModeCommand& c) {
  lcdr_msgs::msg::ModeRequest m;
  m.request_id(c.request_id);
  m.mode(static_cast<std::uint8_t>(c.mode));
  m.requester(c.requester);
  return m;
}

ModeCommand fromDds(const lcdr_msgs::msg::ModeRequest& m) { return {m.request_id(), m.mode(), m.requester()}; }

// ---- participant and QoS ---------------------------------------------------------------------

rtps::Locator_t udpLocator(const std::string& address) {
  rtps::Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  rtps::IPLocator::setIPv4(loc, address);
  loc.port = 0;   // 0: Fast DDS uses the well-known ports of the domain
  return loc;
}

dds::DomainParticipantQos participantQos(const ParticipantOptions& o) {
  dds::DomainParticipantQos q = dds::PARTICIPANT_QOS_DEFAULT;
  q.name(o.name);
  q.transport().use_builtin_transports = false;
  auto udp = std::make_shared<eprosima::fastdds::rtps::UDPv4TransportDescriptor>();
  for (const std::string& address : o.interfaces) udp->interfaceWhiteList.push_back(address);
  q.transport().user_transports.push_back(udp);
  if (o.shared_memory) {
    q.transport().user_transports.push_back(std::make_shared<eprosima::fastdds::rtps::SharedMemTransportDescriptor>());
  }
  // A metatraffic unicast locator of our own disables the default multicast discovery
  // locators; discovery is then unicast to the initial peers only.
  for (const std::string& address : o.interfaces)
    q.wire_protocol().builtin.metatrafficUnicastLocatorList.push_back(udpLocator(address));
  for (const std::string& peer : o.initial_peers) q.wire_protocol().builtin.initialPeersList.push_back(udpLocator(peer));
  if (o.security.enabled()) {
    auto& p = q.properties().properties();
    // Fast DDS 2.9 takes "file://" + path (it strips the 7 characters), so an absolute path
    // gives "file:///...".
    auto file = [](const std::string& path) {
      std::error_code ec;
      const auto absolute = std::filesystem::absolute(path, ec);
      return "file://" + (ec ? path : absolute.string());
    };
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(o.security.identity_ca));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(o.security.identity_certificate));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(o.security.private_key));
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(o.security.permissions_ca));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance", file(o.security.governance));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions", file(o.security.permissions));
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  return q;
}

eprosima::fastrtps::Duration_t duration(double ms) {
  const double s = ms * 1e-3;
  const auto sec = static_cast<std::int32_t>(std::floor(s));
  return eprosima::fastrtps::Duration_t(sec, static_cast<std::uint32_t>(std::llround((s - sec) * 1e9)));
}

enum class Qos { kState, kCommand, kAck, kPosition };

dds::DataWriterQos writerQos(Qos kind, double deadline_ms) {
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  switch (kind) {
    case Qos::kState:
      q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
      q.history().depth = 1;
      q.deadline().period = duration(deadline_ms);
      break;
    case Qos::kCommand: q.history().depth = 100; break;
    case Qos::kAck:
      q.history().depth = 100;
      q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
      break;
    case Qos::kPosition: q.history().depth = 1; break;
  }
  return q;
}

dds::DataReaderQos readerQos(Qos kind, double deadline_ms) {
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.durability().kind = dds::VOLATILE_DURABILITY_QOS;
  q.reliability().kind = dds::RELIABLE_RELIABILITY_QOS;
  switch (kind) {
    case Qos::kState:
      q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;
      q.history().depth = 1;
      q.deadline().period = duration(deadline_ms);
      break;
    case Qos::kCommand: q.history().depth = 100; break;
    case Qos::kAck:
      q.history().depth = 100;
      q.durability().kind = dds::TRANSIENT_LOCAL_DURABILITY_QOS;
      break;
    case Qos::kPosition:
      q.reliability().kind = dds::BEST_EFFORT_RELIABILITY_QOS;   // what `ros2 topic echo` may ask for too
      q.history().depth = 1;
      break;
  }
  return q;
}

// Records what remote participants announce (type names of writers) and failed authentications.
class ParticipantListener : public dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(dds::DomainParticipant* participant, rtps::WriterDiscoveryInfo&& info) override {
    if (info.info.guid().guidPrefix == participant->guid().guidPrefix) return;   // our own writer
    std::lock_guard<std::mutex> lock(mutex_);
    if (info.status == rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) {
      writer_types_[info.info.topicName().to_string()] = info.info.typeName().to_string();
    }
  }
#if HAVE_SECURITY
  void onParticipantAuthentication(dds::DomainParticipant*, rtps::ParticipantAuthenticationInfo&& info) override {
    if (info.status == rtps::ParticipantAuthenticationInfo::UNAUTHORIZED_PARTICIPANT) {
      std::lock_guard<std::mutex> lock(mutex_);
      ++failed_authentications_;
    }
  }
#endif
  std::map<std::string, std::string> writerTypes() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return writer_types_;
  }
  int failedAuthentications() const {
    std::lock_guard<std::mutex> lock(mutex_);
    return failed_authentications_;
  }

 private:
  mutable std::mutex mutex_;
  std::map<std::string, std::string> writer_types_;
  int failed_authentications_ = 0;
};

// Counts the offered-deadline misses of the writers it is attached to (a late publication).
// Every writer has it: Fast DDS 2.9.1 dereferences a bad listener when a writer *without* a
// listener misses its deadline and the participant has one (SIGSEGV in
// DataWriterImpl::deadline_missed, fixed upstream in eProsima/Fast-DDS PR 3423, not in Debian's
// 2.9.1+ds-1+deb12u2); the participant's listener also gets no DCPS statuses (mask none).
class WriterListener : public dds::DataWriterListener {
 public:
  void on_offered_deadline_missed(dds::DataWriter*, const dds::OfferedDeadlineMissedStatus&) override { ++misses_; }
  int misses() const { return misses_.load(); }

 private:
  std::atomic<int> misses_{0};
};

// A participant with one publisher and one subscriber; deletes everything on destruction.
class Participant {
 public:
  explicit Participant(const ParticipantOptions& options) {
    auto* factory = dds::DomainParticipantFactory::get_instance();
    // Discovery and authentication callbacks only (they are not DCPS statuses).
    participant_ = factory->create_participant(static_cast<dds::DomainId_t>(options.domain_id),
                                               participantQos(options), &listener_, dds::StatusMask::none());
    if (participant_ == nullptr) {
      throw std::runtime_error("cannot create the DDS participant on domain " + std::to_string(options.domain_id) +
                               (options.security.enabled() ? " (check the DDS-Security files)" : ""));
    }
    publisher_ = participant_->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
    subscriber_ = participant_->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
    if (publisher_ == nullptr || subscriber_ == nullptr) fail("publisher/subscriber");
  }
  ~Participant() {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  dds::Topic* topic(const std::string& name, dds::TypeSupport type) {
    if (types_.count(type.get_type_name()) == 0) {
      if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) fail("type " + type.get_type_name());
      types_[type.get_type_name()] = type;
    }
    dds::Topic* t = participant_->create_topic(name, type.get_type_name(), dds::TOPIC_QOS_DEFAULT);
    if (t == nullptr) fail("topic " + name);
    return t;
  }
  dds::DataWriter* writer(const std::string& name, dds::TypeSupport type, Qos qos, double deadline_ms) {
    dds::DataWriter* w = publisher_->create_datawriter(topic(name, type), writerQos(qos, deadline_ms), &writer_listener_,
                                                       dds::StatusMask::offered_deadline_missed());
    if (w == nullptr) fail("writer on " + name);
    return w;
  }
  dds::DataReader* reader(const std::string& name, dds::TypeSupport type, Qos qos, double deadline_ms) {
    dds::DataReader* r = subscriber_->create_datareader(topic(name, type), readerQos(qos, deadline_ms));
    if (r == nullptr) fail("reader on " + name);
    return r;
  }
  const ParticipantListener& listener() const { return listener_; }
  int offeredDeadlineMisses() const { return writer_listener_.misses(); }

 private:
  [[noreturn]] void fail(const std::string& what) {
    participant_->delete_contained_entities();
    dds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
    participant_ = nullptr;
    throw std::runtime_error("cannot create the DDS " + what + " (access control may forbid it)");
  }

  ParticipantListener listener_;
  WriterListener writer_listener_;
  dds::DomainParticipant* participant_ = nullptr;
  dds::Publisher* publisher_ = nullptr;
  dds::Subscriber* subscriber_ = nullptr;
  std::map<std::string, dds::TypeSupport> types_;
};

template <class T>
bool takeOne(dds::DataReader* reader, T& out) {
  dds::SampleInfo info;
  while (reader->take_next_sample(&out, &info) == ReturnCode_t::RETCODE_OK) {
    if (info.valid_data) return true;
  }
  return false;
}

}  // namespace

ParticipantOptions participantOptions(const config::DdsConfig& d, const std::string& name, int domain_id) {
  ParticipantOptions o;
  o.name = name;
  o.domain_id = domain_id >= 0 ? domain_id : d.domain_id;
  o.interfaces = d.interfaces;
  o.initial_peers = d.initial_peers;
  o.shared_memory = d.shared_memory;
  o.security = d.security;
  return o;
}

namespace {

std::vector<std::string> addressList(const std::string& text, const std::string& option) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    in_addr a{};
    if (::inet_pton(AF_INET, item.c_str(), &a) != 1)
      throw std::invalid_argument(option + ": '" + item + "' is not an IPv4 address (expected e.g. 127.0.0.1,192.168.10.2)");
    out.push_back(item);
  }
  if (out.empty()) throw std::invalid_argument(option + ": expected a comma-separated list of IPv4 addresses, got '" + text + "'");
  return out;
}

}  // namespace

void overrideTransport(ParticipantOptions& options, const std::string& interfaces, const std::string& peers) {
  if (!interfaces.empty()) options.interfaces = addressList(interfaces, "--interfaces");
  if (!peers.empty()) options.initial_peers = addressList(peers, "--peers");
}

std::string joinAddresses(const std::vector<std::string>& addresses) {
  std::string out;
  for (const auto& a : addresses) out += (out.empty() ? "" : ",") + a;
  return out;
}

// ---- BridgeEndpoint ----------------------------------------------------------------------------

struct BridgeEndpoint::Impl {
  explicit Impl(const ParticipantOptions& o, double deadline_ms)
      : participant(o),
        state(participant.writer(kTopicState, dds::TypeSupport(new lcdr_msgs::msg::StatePubSubType()), Qos::kState, deadline_ms)),
        health(participant.writer(kTopicHealth, dds::TypeSupport(new lcdr_msgs::msg::HealthPubSubType()), Qos::kState, deadline_ms)),
        ack(participant.writer(kTopicAck, dds::TypeSupport(new lcdr_msgs::msg::AckPubSubType()), Qos::kAck, 0)),
        position(participant.writer(kTopicPosition, dds::TypeSupport(new geometry_msgs::msg::PointStampedPubSubType()),
                                    Qos::kPosition, 0)),
        mission(participant.reader(kTopicMission, dds::TypeSupport(new lcdr_msgs::msg::MissionPubSubType()), Qos::kCommand, 0)),
        mode(participant.reader(kTopicMode, dds::TypeSupport(new lcdr_msgs::msg::ModeRequestPubSubType()), Qos::kCommand, 0)) {}

  Participant participant;
  dds::DataWriter* state;
  dds::DataWriter* health;
  dds::DataWriter* ack;
  dds::DataWriter* position;
  dds::DataReader* mission;
  dds::DataReader* mode;
};

BridgeEndpoint::BridgeEndpoint(const ParticipantOptions& options, double deadline_ms)
    : impl_(std::make_unique<Impl>(options, deadline_ms)) {}

BridgeEndpoint::~BridgeEndpoint() = default;

void BridgeEndpoint::publishState(const StateSample& state) {
  lcdr_msgs::msg::State m = toDds(state);
  impl_->state->write(&m);
}

void BridgeEndpoint::publishPosition(const Eigen::Vector3d& p, std::int64_t utime) {
  geometry_msgs::msg::PointStamped m;
  m.header().stamp().sec(static_cast<std::int32_t>(utime / 1000000));
  m.header().stamp().nanosec(static_cast<std::uint32_t>((utime % 1000000) * 1000));
  m.header().frame_id(kPositionFrameId);
  m.point_().x(p.x());
  m.point_().y(p.y());
  m.point_().z(p.z());
  impl_->position->write(&m);
}

void BridgeEndpoint::publishHealth(const HealthSample& health) {
  lcdr_msgs::msg::Health m = toDds(health);
  impl_->health->write(&m);
}

void BridgeEndpoint::publishAck(const AckSample& ack) {
  lcdr_msgs::msg::Ack m = toDds(ack);
  impl_->ack->write(&m);
}

void BridgeEndpoint::takeCommands(const std::function<void(const MissionCommand&)>& on_mission,
                                  const std::function<void(const ModeCommand&)>& on_mode) {
  lcdr_msgs::msg::Mission mission;
  while (takeOne(impl_->mission, mission)) on_mission(fromDds(mission));
  lcdr_msgs::msg::ModeRequest mode;
  while (takeOne(impl_->mode, mode)) on_mode(fromDds(mode));
}

int BridgeEndpoint::failedAuthentications() const { return impl_->participant.listener().failedAuthentications(); }

int BridgeEndpoint::offeredDeadlineMisses() const { return impl_->participant.offeredDeadlineMisses(); }

// ---- SupervisorEndpoint ------------------------------------------------------------------------

struct SupervisorEndpoint::Impl {
  explicit Impl(const ParticipantOptions& o, double deadline_ms)
      : participant(o),
        state(participant.reader(kTopicState, dds::TypeSupport(new lcdr_msgs::msg::StatePubSubType()), Qos::kState, deadline_ms)),
        health(participant.reader(kTopicHealth, dds::TypeSupport(new lcdr_msgs::msg::HealthPubSubType()), Qos::kState, deadline_ms)),
        ack(participant.reader(kTopicAck, dds::TypeSupport(new lcdr_msgs::msg::AckPubSubType()), Qos::kAck, 0)),
        position(participant.reader(kTopicPosition, dds::TypeSupport(new geometry_msgs::msg::PointStampedPubSubType()),
                                    Qos::kPosition, 0)),
        mission(participant.writer(kTopicMission, dds::TypeSupport(new lcdr_msgs::msg::MissionPubSubType()), Qos::kCommand, 0)),
        mode(participant.writer(kTopicMode, dds::TypeSupport(new lcdr_msgs::msg::ModeRequestPubSubType()), Qos::kCommand, 0)) {}

  Participant participant;
  dds::DataReader* state;
  dds::DataReader* health;
  dds::DataReader* ack;
  dds::DataReader* position;
  dds::DataWriter* mission;
  dds::DataWriter* mode;
};

SupervisorEndpoint::SupervisorEndpoint(const ParticipantOptions& options, double deadline_ms)
    : impl_(std::make_unique<Impl>(options, deadline_ms)) {}

SupervisorEndpoint::~SupervisorEndpoint() = default;

bool SupervisorEndpoint::takeState(StateSample& out) {
  lcdr_msgs::msg::State m;
  if (!takeOne(impl_->state, m)) return false;
  out = fromDds(m);
  return true;
}

bool SupervisorEndpoint::takeHealth(HealthSample& out) {
  lcdr_msgs::msg::Health m;
  if (!takeOne(impl_->health, m)) return false;
  out = fromDds(m);
  return true;
}

bool SupervisorEndpoint::takeAck(AckSample& out) {
  lcdr_msgs::msg::Ack m;
  if (!takeOne(impl_->ack, m)) return false;
  out = fromDds(m);
  return true;
}

bool SupervisorEndpoint::takePosition(Eigen::Vector3d& p, std::int64_t& utime) {
  geometry_msgs::msg::PointStamped m;
  if (!takeOne(impl_->position, m)) return false;
  p = {m.point_().x(), m.point_().y(), m.point_().z()};
  utime = static_cast<std::int64_t>(m.header().stamp().sec()) * 1000000 + m.header().stamp().nanosec() / 1000;
  return true;
}

void SupervisorEndpoint::sendMission(const MissionCommand& command) {
  lcdr_msgs::msg::Mission m = toDds(command);
  impl_->mission->write(&m);
}

void SupervisorEndpoint::sendMode(const ModeCommand& command) {
  lcdr_msgs::msg::ModeRequest m = toDds(command);
  impl_->mode->write(&m);
}

bool SupervisorEndpoint::commandsMatched() {
  dds::PublicationMatchedStatus a, b;
  dds::SubscriptionMatchedStatus c;
  impl_->mission->get_publication_matched_status(a);
  impl_->mode->get_publication_matched_status(b);
  impl_->ack->get_subscription_matched_status(c);
  return a.current_count > 0 && b.current_count > 0 && c.current_count > 0;
}

bool SupervisorEndpoint::stateMatched() {
  dds::SubscriptionMatchedStatus s;
  impl_->state->get_subscription_matched_status(s);
  return s.current_count > 0;
}

int SupervisorEndpoint::stateDeadlineMisses() {
  dds::RequestedDeadlineMissedStatus s;
  impl_->state->get_requested_deadline_missed_status(s);
  return s.total_count;
}

std::map<std::string, std::string> SupervisorEndpoint::discoveredWriterTypes() const {
  return impl_->participant.listener().writerTypes();
}

}  // namespace lcdr::dds_bridge
