// lcdr-record: records every channel of an LCM URL into an LCM log (the format of lcm-logger,
// read by lcm-logplayer, lcm::LogFile and libs/runlog), built so that it loses nothing while
// it runs below the loop's priority.
//
// Why not lcm-logger: LCM 1.3.1 keeps at most 30 undelivered messages per subscription and
// lcm-logger writes the log in the thread that takes them, so a write that blocks (the page
// cache throttling a busy disk) or a scheduling gap of ~1.5 ms at lockstep rates drops
// messages; measured on a loaded 2-core host with lcm-logger under SCHED_FIFO 1: 13-70 of
// ~30,000 lost per 5 s lockstep run, and 406 in a 5 s real-time run (deploy/README.md, "The
// recorder"). Here the subscription's queue is large, the LCM thread only copies each message
// into memory, and a writer thread writes and flushes the log. What could still be lost (a
// kernel receive buffer overrun, or the memory cap below) is counted and printed, and the
// analysis counts it from the publishers' seq numbers (runlog).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

namespace lcdr::launch {

struct RecordOptions {
  std::string lcm_url;
  std::string log_path;
  bool force = false;                    ///< overwrite an existing log
  int flush_interval_ms = 100;           ///< the writer flushes the log this often
  std::size_t max_buffered_bytes = std::size_t{1} << 30;   ///< messages waiting for the disk, at most
};

struct RecordStats {
  std::int64_t recorded = 0;             ///< written to the log
  std::int64_t dropped = 0;              ///< not written: the memory cap was reached
  std::size_t peak_buffered_bytes = 0;
};

/// Records until `stop` becomes true, then writes what is still buffered and closes the log.
/// Throws std::runtime_error naming the URL or the file if LCM or the log cannot be opened.
RecordStats record(const RecordOptions& options, const std::atomic<bool>& stop);

}  // namespace lcdr::launch
