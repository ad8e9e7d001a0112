#include "lcdr/launch/record.h"

#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

namespace lcdr::launch {
namespace {

// A subscription queue this long never fills at the loop's rates (~25,000 messages per second
// in lockstep): the LCM thread only copies messages out of it.
constexpr int kQueueCapacity = 1 << 20;

struct Message {
  std::int64_t utime = 0;
  std::string channel;
  std::vector<std::uint8_t> data;
};

struct Shared {
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<Message> queue;
  std::size_t buffered = 0;
  std::size_t max_buffered = 0;
  RecordStats stats;
  bool done = false;
};

void onMessage(const lcm_recv_buf_t* rbuf, const char* channel, void* user) {
  Shared& s = *static_cast<Shared*>(user);
  Message m;
  m.utime = rbuf->recv_utime;
  m.channel = channel;
  const auto* bytes = static_cast<const std::uint8_t*>(rbuf->data);
  m.data.assign(bytes, bytes + rbuf->data_size);
  const std::size_t size = m.data.size() + m.channel.size();
  {
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.buffered + size > s.max_buffered) {
      ++s.stats.dropped;
      return;
    }
    s.buffered += size;
    if (s.buffered > s.stats.peak_buffered_bytes) s.stats.peak_buffered_bytes = s.buffered;
    s.queue.push_back(std::move(m));
  }
  s.wake.notify_one();
}

void writer(Shared& s, lcm_eventlog_t* log, int flush_interval_ms) {
  std::int64_t eventnum = 0;
  auto next_flush = std::chrono::steady_clock::now() + std::chrono::milliseconds(flush_interval_ms);
  std::deque<Message> batch;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(s.mutex);
      s.wake.wait_until(lock, next_flush, [&] { return !s.queue.empty() || s.done; });
      batch.swap(s.queue);
      for (const auto& m : batch) s.buffered -= m.data.size() + m.channel.size();
      if (batch.empty() && s.done) break;
    }
    for (auto& m : batch) {
      lcm_eventlog_event_t e{};
      e.eventnum = eventnum++;
      e.timestamp = m.utime;
      e.channellen = static_cast<int32_t>(m.channel.size());
      e.datalen = static_cast<int32_t>(m.data.size());
      e.channel = m.channel.data();
      e.data = m.data.data();
      if (lcm_eventlog_write_event(log, &e) == 0) {
        std::lock_guard<std::mutex> lock(s.mutex);
        ++s.stats.recorded;
      }
    }
    batch.clear();
    if (std::chrono::steady_clock::now() >= next_flush) {
      std::fflush(log->f);
      next_flush = std::chrono::steady_clock::now() + std::chrono::milliseconds(flush_interval_ms);
    }
  }
  std::fflush(log->f);
}

}  // namespace

RecordStats record(const RecordOptions& options, const std::atomic<bool>& stop) {
  struct stat st {};
  if (!options.force && ::stat(options.log_path.c_str(), &st) == 0)
    throw std::runtime_error(options.log_path + " exists; --force overwrites it");
  lcm_t* lcm = lcm_create(options.lcm_url.c_str());
  if (lcm == nullptr) throw std::runtime_error("cannot use LCM on '" + options.lcm_url + "'");
  lcm_eventlog_t* log = lcm_eventlog_create(options.log_path.c_str(), "w");
  if (log == nullptr) {
    lcm_destroy(lcm);
    throw std::runtime_error("cannot write " + options.log_path + ": " + std::strerror(errno));
  }
  Shared shared;
  shared.max_buffered = options.max_buffered_bytes;
  lcm_subscription_t* sub = lcm_subscribe(lcm, ".*", &onMessage, &shared);
  lcm_subscription_set_queue_capacity(sub, kQueueCapacity);
  std::thread write_thread(writer, std::ref(shared), log, options.flush_interval_ms);
  while (!stop.load()) lcm_handle_timeout(lcm, 50);
  lcm_unsubscribe(lcm, sub);
  {
    std::lock_guard<std::mutex> lock(shared.mutex);
    shared.done = true;
  }
  shared.wake.notify_one();
  write_thread.join();
  lcm_eventlog_destroy(log);
  lcm_destroy(lcm);
  return shared.stats;
}

}  // namespace lcdr::launch
