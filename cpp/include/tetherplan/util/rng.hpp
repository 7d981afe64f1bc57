// A small, fully specified random generator (xoshiro256** seeded through
// splitmix64). std::uniform_real_distribution is implementation-defined, so
// results would differ between standard libraries; this does not.
#pragma once

#include <cstdint>

namespace tetherplan {

class Rng {
 public:
  explicit Rng(uint64_t seed);
  uint64_t next();
  double uniform();                      // [0, 1)
  double uniform(double lo, double hi);  // [lo, hi)

  // A seed for the i-th item of a batch, independent of batch order.
  static uint64_t derive(uint64_t seed, uint64_t index);

 private:
  uint64_t s_[4];
};

}  // namespace tetherplan
