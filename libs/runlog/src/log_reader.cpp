#include "lcdr/runlog/log_reader.h"

#include <filesystem>

namespace lcdr::runlog {

std::int64_t forEachEvent(const std::string& path, const std::function<void(const lcm::LogEvent&)>& fn) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw LogError("cannot read the log " + path + ": no such file");
  const auto size = std::filesystem::file_size(path, ec);
  lcm::LogFile log(path, "r");
  if (!log.good()) throw LogError("cannot open the log " + path);
  std::int64_t n = 0;
  for (const lcm::LogEvent* e = log.readNextEvent(); e != nullptr; e = log.readNextEvent()) {
    fn(*e);
    ++n;
  }
  if (n == 0 && !ec && size > 0) throw LogError(path + " is not an LCM log (no event could be read)");
  return n;
}

ChannelStats& ChannelAccounting::count(const lcm::LogEvent& event) {
  ChannelStats& c = channels_[event.channel];
  if (c.messages == 0) {
    c.channel = event.channel;
    c.first_timestamp_us = event.timestamp;
  }
  ++c.messages;
  c.last_timestamp_us = event.timestamp;
  return c;
}

void ChannelAccounting::add(const lcm::LogEvent& event, bool decoded, std::int64_t seq, const std::string& publisher) {
  ChannelStats& c = count(event);
  if (!decoded) {
    ++c.decode_errors;
    return;
  }
  const auto key = std::make_pair(event.channel, publisher);
  const auto it = last_seq_.find(key);
  if (it != last_seq_.end()) {
    if (seq > it->second + 1) {
      c.lost += seq - it->second - 1;
    } else if (seq <= it->second) {
      ++c.restarts;
    }
  }
  last_seq_[key] = seq;
}

void ChannelAccounting::addOther(const lcm::LogEvent& event) { count(event); }

std::vector<ChannelStats> ChannelAccounting::stats() const {
  std::vector<ChannelStats> out;
  for (const auto& kv : channels_) out.push_back(kv.second);
  return out;
}

std::int64_t ChannelAccounting::totalLost() const {
  std::int64_t n = 0;
  for (const auto& kv : channels_) n += kv.second.lost;
  return n;
}

}  // namespace lcdr::runlog
