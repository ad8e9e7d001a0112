// Reading LCM logs (lcm-logger's format) with lcm::LogFile, and accounting for what a
// recording holds: per channel (and per publisher, for HEARTBEAT) the messages, the
// undecodable ones, and the ones lost on the way to the recorder, found from the gaps in
// the publishers' `seq` numbers (every LCDR message carries one; docs/architecture.md).
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include <lcm/lcm-cpp.hpp>

namespace lcdr::runlog {

/// The log cannot be opened or read: the tools exit with code 2.
class LogError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Calls `fn` for every event of the log at `path`, in order. Throws LogError if the
/// file cannot be opened (or is not an LCM log: no event at all in a non-empty file).
/// Returns the number of events.
std::int64_t forEachEvent(const std::string& path, const std::function<void(const lcm::LogEvent&)>& fn);

/// Decodes an event's payload as Msg; false (and msg unspecified) if it does not decode,
/// including lcm-gen's throw on negative array counts.
template <class Msg>
bool decodeEvent(const lcm::LogEvent& event, Msg& msg) {
  try {
    return msg.decode(event.data, 0, static_cast<int>(event.datalen)) >= 0;
  } catch (const std::exception&) {
    return false;
  }
}

/// What the recording holds of one channel.
struct ChannelStats {
  std::string channel;
  std::int64_t messages = 0;        ///< events recorded
  std::int64_t decode_errors = 0;   ///< events whose payload did not decode as the channel's type
  std::int64_t lost = 0;            ///< missing seq numbers: sent but not recorded
  std::int64_t restarts = 0;        ///< a publisher's seq went back (a process restarted)
  std::int64_t first_timestamp_us = 0, last_timestamp_us = 0;   ///< recorder's clock
};

/// Accumulates ChannelStats from events. `seq` is the decoded message's seq, `publisher`
/// tells publishers of one channel apart ("" if there is one; HEARTBEAT: the process
/// name). A seq that goes back counts as a restart of that publisher, not as a loss.
class ChannelAccounting {
 public:
  void add(const lcm::LogEvent& event, bool decoded, std::int64_t seq, const std::string& publisher = "");
  /// A channel that is not the project's: its messages are counted, nothing else.
  void addOther(const lcm::LogEvent& event);
  /// Sorted by channel name.
  std::vector<ChannelStats> stats() const;
  std::int64_t totalLost() const;

 private:
  ChannelStats& count(const lcm::LogEvent& event);
  std::map<std::string, ChannelStats> channels_;
  std::map<std::pair<std::string, std::string>, std::int64_t> last_seq_;
};

}  // namespace lcdr::runlog
