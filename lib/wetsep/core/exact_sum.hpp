// A sum of doubles whose result does not depend on the order of its terms: each term is cut to a
// fixed point (its bits below 2^-kLowBit dropped, toward zero) and added exactly into integer
// limbs. Sums of parts add limb by limb (an integer sum over the ranks of a run, in any order),
// so a run across ranks and a run as one process get the same bits from the same terms.
//
// Range: terms and sums of magnitude below 2^kHighBit; 2^31 terms at most per sum. A term at or
// above 2^kHighBit, or one that is not finite, makes the sum not finite (value() is NaN).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace wetsep {

class ExactSum {
 public:
  static constexpr int kLowBit = 160;   // the last bit kept: 2^-160
  static constexpr int kHighBit = 64;   // terms below 2^64 in magnitude
  static constexpr int kLimbBits = 32;  // bits per limb (the rest of an int64 takes carries)
  static constexpr int kLimbs = (kLowBit + kHighBit) / kLimbBits + 1;

  void add(double v) {
    if (v == 0.0) return;
    if (!std::isfinite(v) || std::fabs(v) >= 0x1p64) {
      bad_ = 1;
      return;
    }
    int e = 0;
    const double m = std::frexp(std::fabs(v), &e);  // |v| = m 2^e, m in [0.5, 1)
    // The mantissa as a 53-bit integer at bit `at` of the fixed point (bit 0 = 2^-kLowBit).
    auto q = static_cast<std::uint64_t>(std::ldexp(m, 53));
    int at = e - 53 + kLowBit;
    if (at < 0) {
      if (-at >= 64) return;
      q >>= -at;
      at = 0;
    }
    const std::int64_t sign = v < 0.0 ? -1 : 1;
    int limb = at / kLimbBits, shift = at % kLimbBits;
    // Up to 53 + 31 bits from `shift`: three limbs of 32 bits.
    const unsigned __int128 wide = static_cast<unsigned __int128>(q) << shift;
    for (int k = 0; k < 3 && limb + k < kLimbs; ++k) {
      const auto part = static_cast<std::int64_t>((wide >> (kLimbBits * k)) & 0xffffffffu);
      limbs_[limb + k] += sign * part;
    }
  }

  // Another sum's terms (the sums of parts, in any order: the same limbs).
  void add(const ExactSum& o) {
    for (int k = 0; k < kLimbs; ++k) limbs_[k] += o.limbs_[k];
    bad_ |= o.bad_;
  }

  // The sum, rounded once from its exact value at kLowBit (carries made, then the limbs from the
  // highest in long double: the same bits wherever the same limbs are).
  double value() const {
    if (bad_) return std::numeric_limits<double>::quiet_NaN();
    std::array<std::int64_t, kLimbs> l = limbs_;
    for (int k = 0; k + 1 < kLimbs; ++k) {           // carries: every limb but the top in [0, 2^32)
      const std::int64_t carry = l[k] >> kLimbBits;  // (arithmetic shift: floor)
      l[k] -= carry * (std::int64_t{1} << kLimbBits);
      l[k + 1] += carry;
    }
    long double s = 0.0L;
    for (int k = kLimbs - 1; k >= 0; --k)
      s += std::ldexp(static_cast<long double>(l[k]), kLimbBits * k - kLowBit);
    return static_cast<double>(s);
  }

  // The limbs and the flag, for a sum over ranks (kWords integers, summed element by element).
  static constexpr int kWords = kLimbs + 1;
  void to_words(long long* w) const {
    for (int k = 0; k < kLimbs; ++k) w[k] = limbs_[k];
    w[kLimbs] = bad_;
  }
  void from_words(const long long* w) {
    for (int k = 0; k < kLimbs; ++k) limbs_[k] = w[k];
    bad_ = w[kLimbs] != 0;
  }

 private:
  std::array<std::int64_t, kLimbs> limbs_{};
  long long bad_ = 0;
};

}  // namespace wetsep
