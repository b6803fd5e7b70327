#include "internal/shortest_number.h"

#include <array>
#include <bit>
#include <charconv>
#include <cstdint>
#include <cstring>

namespace formation::internal {
namespace {

__extension__ using Uint128 = unsigned __int128;

// The range handled here: biased exponents 953..1075, |value| in [2^-70, 2^53).
// value = c 2^q with q in [-122, 0], so the decimal exponent k of the
// digits is in [-37, 0] and 10^-k is an integer below 2^123.
constexpr int kMinBiased = 953;
constexpr int kMaxBiased = 1075;
constexpr int kMaxPow = 37;

// 10^n scaled into [2^127, 2^128) (exactly: 10^n has at most 123 bits), and
// floor(log2 10^n).
struct Pow10 {
  std::uint64_t hi, lo;
  int log2;
};

constexpr std::array<Pow10, kMaxPow + 1> MakePow10() {
  std::array<Pow10, kMaxPow + 1> table{};
  Uint128 p = 1;
  for (int n = 0; n <= kMaxPow; ++n, p *= 10) {
    int bits = 0;
    for (Uint128 x = p; x != 0; x >>= 1) ++bits;
    const Uint128 g = p << (128 - bits);
    table[n] = {static_cast<std::uint64_t>(g >> 64), static_cast<std::uint64_t>(g), bits - 1};
  }
  return table;
}
constexpr std::array<Pow10, kMaxPow + 1> kPow10 = MakePow10();

// floor(q log10 2) and floor(log10(3/4 2^q)), in fixed point.
constexpr int FloorLog10Pow2(int q) { return (q * 1262611) >> 22; }
constexpr int FloorLog10ThreeQuartersPow2(int q) { return (q * 1262611 - 524031) >> 22; }

// Checks the two above against exact integers over the whole range, and that
// every shift h below keeps 4 c + 2 < 2^55 within 64 bits.
constexpr bool ExponentsAreExact() {
  for (int q = kMinBiased - 1075; q <= kMaxBiased - 1075; ++q) {
    const int m = -q;
    const Uint128 two_m = Uint128(1) << m;
    const int n = -FloorLog10Pow2(q);  // 10^-n <= 2^q < 10^(1-n)
    if (n < 0 || n > kMaxPow) return false;
    Uint128 ten_n = 1;
    for (int i = 0; i < n; ++i) ten_n *= 10;
    if (!(two_m <= ten_n) || !(n == 0 || ten_n / 10 < two_m)) return false;
    const int n34 = -FloorLog10ThreeQuartersPow2(q);  // 10^-n <= 3 2^(q-2) < 10^(1-n)
    if (n34 < 1 || n34 > kMaxPow) return false;
    Uint128 ten_n34 = 1;
    for (int i = 0; i < n34; ++i) ten_n34 *= 10;
    if (!(4 * two_m <= 3 * ten_n34) || !(3 * (ten_n34 / 10) < 4 * two_m)) return false;
    for (const int nn : {n, n34}) {
      const int h = q + kPow10[nn].log2 + 1;
      if (h < 0 || h > 8) return false;
    }
  }
  return true;
}
static_assert(ExponentsAreExact());

// floor(g x / 2^128), with its lowest bit set when the division leaves a
// remainder ("round to odd"): exact, from the full 192-bit product.
std::uint64_t RoundToOdd(const Pow10& g, std::uint64_t x) {
  const Uint128 low = Uint128(g.lo) * x;
  const Uint128 high = Uint128(g.hi) * x + (low >> 64);
  const bool remainder = (static_cast<std::uint64_t>(high) | static_cast<std::uint64_t>(low)) != 0;
  return static_cast<std::uint64_t>(high >> 64) | (remainder ? 1 : 0);
}

constexpr char kDigitPairs[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

constexpr std::array<std::uint64_t, 18> MakePowers() {
  std::array<std::uint64_t, 18> p{};
  p[0] = 1;
  for (int i = 1; i < 18; ++i) p[i] = 10 * p[i - 1];
  return p;
}
constexpr std::array<std::uint64_t, 18> kPowers = MakePowers();

// The number of decimal digits of v, 0 < v < 10^17.
int DigitCount(std::uint64_t v) {
  const int guess = ((64 - std::countl_zero(v)) * 1233) >> 12;  // floor(log10 2^bits)
  return guess + (v >= kPowers[guess] ? 1 : 0);
}

void WriteFour(char* out, std::uint32_t v) {  // v < 10^4, zero-padded
  const std::uint32_t hi = v / 100, lo = v - 100 * hi;
  std::memcpy(out, kDigitPairs + 2 * hi, 2);
  std::memcpy(out + 2, kDigitPairs + 2 * lo, 2);
}
void WriteEight(char* out, std::uint32_t v) {  // v < 10^8, zero-padded
  const std::uint32_t hi = v / 10000;
  WriteFour(out, hi);
  WriteFour(out + 4, v - 10000 * hi);
}
// v < 10^17 as 17 digits, zero-padded.
void WriteSeventeen(char* out, std::uint64_t v) {
  const std::uint64_t top = v / 100000000;
  const std::uint32_t first = static_cast<std::uint32_t>(top / 100000000);
  out[0] = static_cast<char>('0' + first);
  WriteEight(out + 1, static_cast<std::uint32_t>(top - std::uint64_t(100000000) * first));
  WriteEight(out + 9, static_cast<std::uint32_t>(v - 100000000 * top));
}

}  // namespace

char* WriteShortest(char* first, double value) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(value);
  const int biased = static_cast<int>((bits >> 52) & 0x7FF);
  const std::uint64_t fraction = bits & ((std::uint64_t(1) << 52) - 1);
  char* p = first;
  if (bits >> 63) *p++ = '-';
  if (biased == 0 && fraction == 0) {
    *p++ = '0';
    return p;
  }
  if (biased < kMinBiased || biased > kMaxBiased) return std::to_chars(first, first + kShortestBufferSize, value).ptr;

  // value = c 2^q. The values that read back to it are those in
  // [(c - 1/2) 2^q, (c + 1/2) 2^q], ends included for an even c, the lower
  // end at c - 1/4 for a power of two (whose lower neighbour is closer).
  const int q = biased - 1075;
  const std::uint64_t c = (std::uint64_t(1) << 52) | fraction;
  const bool closer_below = fraction == 0;
  const int k = closer_below ? FloorLog10ThreeQuartersPow2(q) : FloorLog10Pow2(q);
  const Pow10& g = kPow10[-k];
  const int h = q + g.log2 + 1;
  // 4 x the interval's ends and the value, times 10^-k, rounded to odd.
  const std::uint64_t cb = c << 2;
  const std::uint64_t vbl = RoundToOdd(g, (cb - 2 + (closer_below ? 1 : 0)) << h);
  const std::uint64_t vb = RoundToOdd(g, cb << h);
  const std::uint64_t vbr = RoundToOdd(g, (cb + 2) << h);
  const std::uint64_t odd = c & 1;
  const std::uint64_t lower = vbl + odd, upper = vbr - odd;

  // One digit fewer if exactly one of the two candidates is in the interval;
  // else the candidate in it, or the closer one (ties to even) when both are.
  std::uint64_t digits = 0;
  int exponent = k;
  const std::uint64_t s = vb >> 2;
  const std::uint64_t sp = s / 10;
  const bool up_in = lower <= 40 * sp, wp_in = 40 * sp + 40 <= upper;
  if (s >= 10 && up_in != wp_in) {
    digits = sp + (wp_in ? 1 : 0);
    exponent = k + 1;
  } else {
    const bool u_in = lower <= 4 * s, w_in = 4 * s + 4 <= upper;
    if (u_in != w_in) {
      digits = s + (w_in ? 1 : 0);
    } else {
      const std::uint64_t mid = 4 * s + 2;
      digits = s + ((vb > mid || (vb == mid && (s & 1) != 0)) ? 1 : 0);
    }
  }
  while (digits % 10 == 0) {
    digits /= 10;
    ++exponent;
  }

  // digits 10^exponent, as %f or %e, whichever is shorter (%f on a tie).
  // The copies have fixed sizes (kShortestBufferSize leaves the room).
  char text[40];
  WriteSeventeen(text, digits);
  std::memset(text + 17, '0', sizeof text - 17);
  const int count = DigitCount(digits);
  const char* d = text + 17 - count;
  const int x = count - 1 + exponent;  // the %e exponent, in [-22, 15] here
  const int scientific_length = count + (count > 1 ? 1 : 0) + 4;
  const int fixed_length = exponent >= 0 ? count + exponent : x >= 0 ? count + 1 : count + 1 - x;
  if (fixed_length <= scientific_length) {
    if (exponent >= 0) {  // an integer below 2^53: count + exponent <= 16
      std::memcpy(p, d, 17);
      std::memset(p + count, '0', 16);
      return p + count + exponent;
    }
    if (x >= 0) {  // d.ddd: at most 17 digits
      std::memcpy(p, d, 17);
      p[x + 1] = '.';
      std::memcpy(p + x + 2, d + x + 1, 16);
      return p + count + 1;
    }
    // 0.000ddd: -x <= 4 on a tie with %e
    std::memset(p, '0', 8);
    p[1] = '.';
    std::memcpy(p + 1 - x, d, 17);
    return p + count + 1 - x;
  }
  p[0] = d[0];
  if (count > 1) {
    p[1] = '.';
    std::memcpy(p + 2, d + 1, 16);
    p += count + 1;
  } else {
    p += 1;
  }
  const int magnitude = x < 0 ? -x : x;  // below 100 here
  p[0] = 'e';
  p[1] = x < 0 ? '-' : '+';
  std::memcpy(p + 2, kDigitPairs + 2 * magnitude, 2);
  return p + 4;
}

}  // namespace formation::internal
