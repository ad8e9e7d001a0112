// Hostile traffic for fault-injection tests (lcdr-fuzz): datagrams for every LCDR channel that
// no process may act on. Four kinds, in turn at random:
//   - random bytes;
//   - the channel's own type, encoded, then truncated (the fingerprint is right, the data short);
//   - another channel's type (a valid encoding, the wrong fingerprint);
//   - the channel's own type, well formed, with absurd contents: non-finite or huge numbers, wrong
//     counts, unknown enums, sample times far in the future, names with control characters,
//     strings that would break a JSON, markdown or gnuplot file.
// None of them is a valid command: a CONTROL_MODE has an unknown mode, a MISSION_REQUEST an
// unknown kind or non-finite numbers, a CABLE_CMD non-finite or wrong-sized tensions, a
// SIM_DISTURBANCE a non-finite force (never `clear`). So a robot under this flood must carry on
// exactly as without it.
#pragma once

#include <array>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace lcdr::fuzz {

enum class Kind { kRandomBytes = 0, kTruncated = 1, kOtherType = 2, kAbsurd = 3 };
inline constexpr int kNumKinds = 4;
const char* toString(Kind kind);

class HostileTraffic {
 public:
  explicit HostileTraffic(std::uint64_t seed);

  /// Every channel of lcdr/channels.h.
  static const std::vector<std::string>& channels();

  /// The next hostile datagram for `channel` (one of channels()); its kind in `kind`.
  std::vector<std::uint8_t> next(const std::string& channel, Kind* kind = nullptr);

  /// A well-formed message of `channel`'s type with absurd contents, encoded.
  std::vector<std::uint8_t> absurd(const std::string& channel);

  const std::array<std::int64_t, kNumKinds>& counts() const { return counts_; }

 private:
  double absurdNumber();
  std::int64_t absurdTime();
  std::string absurdText();

  std::mt19937_64 rng_;
  std::array<std::int64_t, kNumKinds> counts_{};
};

}  // namespace lcdr::fuzz
