#include "haven/monitor/monitor.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstring>
#include <map>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <fmt/format.h>

#include "haven/core/did_you_mean.hpp"
#include "haven/monitor/filter.hpp"

namespace haven::monitor {

std::string_view to_string(TestResult r) {
  switch (r) {
    case TestResult::pass: return "PASS";
    case TestResult::fail: return "FAIL";
    case TestResult::unknown: return "UNKNOWN";
  }
  return "UNKNOWN";
}

namespace {

// "No such position": far below any step, so that `last >= lo` is false for every window.
constexpr std::int64_t kNever = std::numeric_limits<std::int64_t>::min() / 4;
constexpr std::uint32_t kNoVnode = std::numeric_limits<std::uint32_t>::max();

constexpr std::uint8_t kNo = static_cast<std::uint8_t>(Truth::no);
constexpr std::uint8_t kYes = static_cast<std::uint8_t>(Truth::yes);
constexpr std::uint8_t kUnknown = static_cast<std::uint8_t>(Truth::unknown);
// How a node reads a child's verdict byte: as is, or Kleene-negated (no <-> yes, unknown stays).
// A 4-entry byte table packed in a word, so that `!` costs no node of its own and no branch:
// F = !G!, R = !(!U!), O = !H!, T = !(!S!), a || b = !(!a && !b), a -> b = !(a && !b).
constexpr std::uint32_t kAsIs = 0x00020100u;     // 0 -> 0, 1 -> 1, 2 -> 2
constexpr std::uint32_t kNegated = 0x00020001u;  // 0 -> 1, 1 -> 0, 2 -> 2
constexpr std::uint8_t through(std::uint32_t table, std::uint8_t v) {
  return static_cast<std::uint8_t>(table >> (8u * v));
}
static_assert(through(kNegated, kNo) == kYes && through(kNegated, kYes) == kNo &&
              through(kNegated, kUnknown) == kUnknown && through(kAsIs, kUnknown) == kUnknown);
// Kleene AND on known bytes: no if either is no, else unknown if either is unknown, else yes.
constexpr std::uint8_t and_bytes(std::uint8_t a, std::uint8_t b) {
  return std::min(a, b) == kNo ? kNo : std::max(a, b);
}
// Kleene XOR on known bytes: unknown if either is unknown.
constexpr std::uint8_t xor_bytes(std::uint8_t a, std::uint8_t b) {
  return std::max(a, b) == kUnknown ? kUnknown : static_cast<std::uint8_t>(a ^ b);
}

// ---- value layer: signals, arithmetic, comparisons, limit checks, filters (one step, no delay)

enum class VOp : std::uint8_t {
  signal,
  constant,
  tau,
  neg,
  add,
  sub,
  mul,
  div,
  abs,
  eq,
  ne,
  lt,
  le,
  gt,
  ge,
  not_op,
  and_op,
  or_op,
  xor_op,
  implies,
  iff,
  call,
  persist,
};

struct VNode {
  VOp op = VOp::constant;
  std::uint32_t a = 0, b = 0;                          // operand vnodes (signal: input index)
  double c = 0;                                        // constant
  std::uint32_t filter = 0, first_arg = 0, nargs = 0;  // call
  // persist: window length and the last positions of FALSE, ERROR and STALE samples
  std::int64_t n = 1, last_f = kNever, last_e = kNever, last_s = kNever;
};

Status worst(Status a, Status b) { return std::max(a, b); }

// Four-valued AND of the limit checker: FALSE beats ERROR beats STALE beats TRUE.
Sample lc_and(Sample x, Sample y) {
  if ((x.status == Status::ok && x.value == 0) || (y.status == Status::ok && y.value == 0))
    return {0, Status::ok};
  Status s = worst(x.status, y.status);
  return {s == Status::ok ? 1.0 : 0.0, s};
}
Sample lc_not(Sample x) {
  return x.status == Status::ok ? Sample{x.value != 0 ? 0.0 : 1.0, Status::ok}
                                : Sample{0, x.status};
}
Sample lc_or(Sample x, Sample y) { return lc_not(lc_and(lc_not(x), lc_not(y))); }

Sample numeric(double v, Status s) {
  if (s != Status::ok) return {0, s};
  if (std::isnan(v)) return {0, Status::error};
  return {v, Status::ok};
}

// ---- temporal layer: every node emits its verdicts in step order into a ring buffer

// Negations live on the edges (see `through`), so one operator each: AND covers && || ->, XOR
// covers xor <->, G covers F, U covers R, H covers O, S covers T. The *_sync variants are for
// nodes whose children are synchronous — they emit exactly one verdict per step, for that step
// (atoms, and boolean and past-time operators over synchronous children) — so that the node
// emits its verdict for step k at step k with no cursors to check: O(1) and branch-light.
enum class TOp : std::uint8_t {
  atom,
  and_sync,
  xor_sync,
  historically_sync,
  since_sync,
  and_op,
  xor_op,
  always,
  always_sync,  // G over a synchronous child: not synchronous itself, but with a faster kernel
  until,
  until_sync,  // U over synchronous operands: not synchronous itself, but with a faster kernel
  historically,
  since,
};

bool has_two_children(TOp op) {
  return op == TOp::and_sync || op == TOp::xor_sync || op == TOp::since_sync || op == TOp::and_op ||
         op == TOp::xor_op || op == TOp::until || op == TOp::until_sync || op == TOp::since;
}
bool is_sync(TOp op) {
  return op == TOp::atom || op == TOp::and_sync || op == TOp::xor_sync ||
         op == TOp::historically_sync || op == TOp::since_sync;
}

// A node's verdicts live in a power-of-two ring inside one arena shared by all nodes (Impl::ring);
// the hot fields come first.
struct TNode {
  TOp op = TOp::atom;
  std::uint32_t c0 = 0, c1 = 0;                // children (atom: vnode)
  std::uint32_t read0 = kAsIs, read1 = kAsIs;  // how c0 / c1 are read (`through`)
  // Ring of verdicts, mask + 1 of them. Truth, not a char type: a store through a char pointer
  // may alias every field of every node, and the compiler would reload them after each push.
  Truth* buf = nullptr;
  std::int64_t mask = 0;
  std::int64_t done = 0;  // verdicts emitted for steps [0, done)
  std::int64_t lo = 0, hi = 0;
  // cursors and last/first positions; their meaning depends on op (see advance_*)
  std::int64_t r0 = 0, r1 = 0;
  std::int64_t s0 = kNever, s1 = kNever, s2 = kNever, s3 = kNever;
  std::int64_t last_unknown = kNever;  // until_sync (advance_until_sync)
  std::int64_t horizon = 0;
  std::int64_t need = 2;    // positions the parents may still read behind `done`
  std::size_t ring_at = 0;  // offset of the ring in the arena
  // Not synchronous: `done` after each step of the current block, minus the block's first step
  // (kBlock entries of Impl::done_at); what a parent at that step may read. It lies in
  // [t + 1 - horizon, t + 1]: 32 bits hold it, as a horizon of 2^31 steps would already need a
  // 2 GiB ring. Synchronous: null, such a node has emitted t + 1 verdicts after the block's
  // step t.
  std::int32_t* done_at = nullptr;

  void push(std::uint8_t v) {
    buf[done & mask] = static_cast<Truth>(v);
    ++done;
  }
};

// What a lagging node's step kernel changes (its count, cursors and last positions) and reads,
// copied out of the node for a block: a local the compiler keeps in registers, which it cannot
// do with the node's fields (the kernels' ring stores and loads might alias them as far as it
// knows).
struct Hot {
  Truth* buf = nullptr;
  std::int64_t mask = 0, done = 0, lo = 0, hi = 0, r0 = 0, r1 = 0;
  std::int64_t s0 = kNever, s1 = kNever, s2 = kNever, s3 = kNever, last_unknown = kNever;
  static Hot of(const TNode& n) {
    return {n.buf, n.mask, n.done, n.lo, n.hi, n.r0, n.r1, n.s0, n.s1, n.s2, n.s3, n.last_unknown};
  }
  void store(TNode& n) const {
    n.done = done;
    n.r0 = r0;
    n.r1 = r1;
    n.s0 = s0;
    n.s1 = s1;
    n.s2 = s2;
    n.s3 = s3;
    n.last_unknown = last_unknown;
  }
  void push(std::uint8_t v) {
    buf[done & mask] = static_cast<Truth>(v);
    ++done;
  }
};

// Steps per block (Monitor::step_block splits longer runs; step() is a block of one). Every ring
// holds kBlock more verdicts than its readers look back, because a child runs through the whole
// block before its parents read it. The per-node, per-block work (dispatch, loading the node's
// state and its readers, the word kernels' first and last word) is about 35 ns a node (blocks of
// 32 against 64 at 10 and 100 formulas of depth 5): 256 steps make it a fraction of a cycle a
// step; 512 gained nothing more (docs/performance/monitor.md, round 11).
constexpr std::int64_t kBlock = 256;
// The longest horizon a formula may have (Monitor::create rejects longer ones): an operator's
// counts within a block (done_at) are 32 bits.
constexpr std::int64_t kMaxHorizon = std::numeric_limits<std::int32_t>::max() - kBlock - 1;
// The most state (the formulas' rings) a monitor allocates: beyond it create() fails with a
// clear error instead of a std::bad_alloc.
constexpr std::size_t kMaxStateBytes = std::size_t{1} << 30;
// A formula's top ring holds more than its horizon (size_buffers), so the state bound alone keeps
// every horizon within the counts; create() checks the horizon first only to name the formula.
static_assert(kMaxStateBytes < static_cast<std::size_t>(kMaxHorizon));
// Steps per word of the word-parallel kernels (masks of 64 bits): a block is up to 4 words.
constexpr std::int64_t kWord = 64;
// Steps the value layer runs at a time within a block (its columns hold kFront samples each, so
// that the inputs, values and atoms of a part stay in the L1 cache).
constexpr std::int64_t kFront = 64;
// What a synchronous node's done_at would hold: t + 1 verdicts after the block's step t.
constexpr std::array<std::int32_t, kBlock> kCountAfter = [] {
  std::array<std::int32_t, kBlock> a{};
  for (std::int32_t t = 0; t < kBlock; ++t) a[static_cast<std::size_t>(t)] = t + 1;
  return a;
}();

// How a kernel reads one child during a block.
struct Reader {
  const Truth* buf = nullptr;
  std::int64_t mask = 0;
  const std::int32_t* done_at = nullptr;  // the child's TNode::done_at
  std::uint32_t how = kAsIs;
  std::uint8_t at(std::int64_t j) const {
    return through(how, static_cast<std::uint8_t>(buf[j & mask]));
  }
  // Whether the child's verdict at j reads as v: the stored byte compared with the one that reads
  // as v (`through` is its own inverse), which a loop computes once, not a shift per read.
  bool reads(std::int64_t j, std::uint8_t v) const {
    return static_cast<std::uint8_t>(buf[j & mask]) == through(how, v);
  }
  // Verdicts the child had emitted by the end of step base + t, all a parent may see then.
  std::int64_t avail(std::int64_t base, std::int64_t t) const {
    return base + (done_at != nullptr ? done_at[t] : t + 1);
  }
};
// A Reader whose child is known to be synchronous, or known not to be: `avail` without the test.
struct SyncReader : Reader {
  std::int64_t avail(std::int64_t base, std::int64_t t) const { return base + t + 1; }
};
struct LaggingReader : Reader {
  std::int64_t avail(std::int64_t base, std::int64_t t) const { return base + done_at[t]; }
};

// ---- word-parallel synchronous nodes
//
// A synchronous node emits one verdict per step, so over a word of up to 64 steps (kWord) its
// verdicts are two 64-bit masks, bit t for step t: `yes` (true) and `unk` (unknown); neither:
// false. Within a block the batch path computes them a word at a time — Kleene AND / XOR in a few
// word operations, H[lo,hi] with window smears and the last positions before the block — and writes
// them to the node's byte ring, which every reader (lagging kernels, the reports, step()) reads as
// before.
struct Masks {
  std::uint64_t yes = 0, unk = 0;
};

// The low `count` bits (count in [0, 64]; fewer than none: none).
constexpr std::uint64_t low_bits(std::int64_t count) {
  return count <= 0 ? 0 : count >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << count) - 1;
}

// Bit i of each of the 8 bytes of x (in byte order) gathered into bits 0-7: the byte of
// position 8i lands at bit 56 + i of the product, with no carries between the terms.
constexpr std::uint64_t gather_bit0(std::uint64_t x) {
  return ((x & 0x0101010101010101ull) * 0x0102040810204080ull) >> 56;
}
// The inverse: bit i of b (0-255) to bit 0 of byte i.
constexpr std::array<std::uint64_t, 256> kSpread = [] {
  std::array<std::uint64_t, 256> t{};
  for (std::uint32_t b = 0; b < 256; ++b)
    for (std::uint32_t i = 0; i < 8; ++i)
      if ((b >> i) & 1u) t[b] |= std::uint64_t{1} << (8 * i);
  return t;
}();
static_assert(gather_bit0(0x0100000000000101ull) == 0x83 && kSpread[0x83] == 0x0100000000000101ull);

// Bit t set iff x has a set bit in [t - w, t] (w >= 0): x or-ed with itself shifted by 1..w, in
// doubling steps; w >= 63: every bit from the lowest set one up.
constexpr std::uint64_t smear(std::uint64_t x, std::int64_t w) {
  if (w >= 63) return x & (~x + 1) ? ~((x & (~x + 1)) - 1) : 0;
  std::int64_t covered = 1;  // x now has bit t set iff the input had one in [t - covered + 1, t]
  while (covered <= w) {
    const std::int64_t s = std::min(covered, w + 1 - covered);
    x |= x << s;
    covered += s;
  }
  return x;
}
static_assert(smear(0b1001, 0) == 0b1001 && smear(0b1001, 2) == 0b111111 &&
              smear(0b100, 70) == ~std::uint64_t{3} && smear(0, 70) == 0);

// Bit t set iff some seed u <= t is followed by `pass` bits at u + 1, ..., t; `carry`: a seed
// just before bit 0. Kogge-Stone's occluded fill: after the round of shift s, g holds what is
// reached within 2s bits and p the positions passing 2s bits in a row.
constexpr std::uint64_t fill(std::uint64_t seeds, std::uint64_t pass, bool carry) {
  std::uint64_t g = seeds | (carry ? pass & 1u : 0u), p = pass;
  for (int s = 1; s < 64; s *= 2) {
    g |= p & (g << s);
    p &= p << s;
  }
  return g;
}
static_assert(fill(0b10, ~0b1000000ull, false) == 0b111110 && fill(0, 0b11, true) == 0b11 &&
              fill(0b1, 0, false) == 0b1);

// The absolute position of the highest set bit of x (bit t: position from + t), or `otherwise`.
constexpr std::int64_t last_position(std::uint64_t x, std::int64_t from, std::int64_t otherwise) {
  return x != 0 ? from + 63 - std::countl_zero(x) : otherwise;
}

// The verdicts of positions [from, from + count) of a child (count <= 64, all emitted), as read
// through `how`. Positions before 0 (never emitted) are reported false: callers mask them.
Masks read_masks(const Reader& r, std::int64_t from, std::int64_t count) {
  const std::int64_t at = from & r.mask;
  const auto* src = reinterpret_cast<const unsigned char*>(r.buf + at);
  alignas(8) unsigned char copy[kWord];
  if (count != kWord || at + kWord > r.mask + 1) {  // short, or wrapping round the ring
    std::memset(copy, 0, sizeof copy);
    const std::int64_t first = std::min(count, r.mask + 1 - at);
    std::memcpy(copy, src, static_cast<std::size_t>(first));
    std::memcpy(copy + first, r.buf, static_cast<std::size_t>(count - first));
    src = copy;
  }
  Masks m;
#if defined(__SSE2__)
  // 16 bytes a compare: a byte's bit 0 is yes, bit 1 unknown, so the bytes 1 and 2 (verdicts
  // are 0, 1 or 2) are the two masks, 16 bits a movemask.
  const __m128i ones = _mm_set1_epi8(1), twos = _mm_set1_epi8(2);
  for (int c = 0; c < 4; ++c) {
    const __m128i x = _mm_loadu_si128(reinterpret_cast<const __m128i*>(src + 16 * c));
    m.yes |= std::uint64_t{static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(x, ones)))}
             << (16 * c);
    m.unk |= std::uint64_t{static_cast<std::uint16_t>(_mm_movemask_epi8(_mm_cmpeq_epi8(x, twos)))}
             << (16 * c);
  }
#else
  for (int c = 0; c < 8; ++c) {
    std::uint64_t x;
    std::memcpy(&x, src + 8 * c, 8);
    m.yes |= gather_bit0(x) << (8 * c);
    m.unk |= gather_bit0(x >> 1) << (8 * c);
  }
#endif
  const std::uint64_t valid = low_bits(count);
  m.yes &= valid;
  m.unk &= valid;
  if (r.how == kNegated) m.yes = ~(m.yes | m.unk) & valid;
  return m;
}

// Emits a synchronous node's verdicts for its next `count` steps (count <= 64) from their masks.
void push_masks(TNode& n, Masks m, std::int64_t count) {
  alignas(8) unsigned char bytes[kWord];
  for (int c = 0; c < 8; ++c) {
    const std::uint64_t x = kSpread[(m.yes >> (8 * c)) & 255u] | kSpread[(m.unk >> (8 * c)) & 255u]
                                                                     << 1;
    std::memcpy(bytes + 8 * c, &x, 8);
  }
  const std::int64_t at = n.done & n.mask;
  if (count == kWord && at + kWord <= n.mask + 1) {
    std::memcpy(n.buf + at, bytes, kWord);
  } else {
    const std::int64_t first = std::min(count, n.mask + 1 - at);
    std::memcpy(n.buf + at, bytes, static_cast<std::size_t>(first));
    std::memcpy(n.buf, bytes + first, static_cast<std::size_t>(count - first));
  }
  n.done += count;
}

// Kleene AND / XOR of two blocks of verdicts (positions `valid`).
Masks and_masks(Masks x, Masks y, std::uint64_t valid) {
  const std::uint64_t yes = x.yes & y.yes;
  const std::uint64_t no = (~(x.yes | x.unk) | ~(y.yes | y.unk)) & valid;
  return {yes, valid & ~(no | yes)};
}
Masks xor_masks(Masks x, Masks y) {
  const std::uint64_t unk = x.unk | y.unk;
  return {(x.yes ^ y.yes) & ~unk, unk};
}

// AND / XOR over synchronous operands, steps [base, base + count) at once (count <= kWord).
void and_sync_word(TNode& n, const Reader& a, const Reader& b, std::int64_t base,
                   std::int64_t count) {
  push_masks(n, and_masks(read_masks(a, base, count), read_masks(b, base, count), low_bits(count)),
             count);
}
void xor_sync_word(TNode& n, const Reader& a, const Reader& b, std::int64_t base,
                   std::int64_t count) {
  push_masks(n, xor_masks(read_masks(a, base, count), read_masks(b, base, count)), count);
}

// H[lo,hi] over a synchronous child, steps [base, base + count) at once (what historically_sync
// does a step at a time): the child position entering the window at step base + t is
// from + t, from = base - lo; the step is false iff a false child verdict lies in its window
// [from + t - w, from + t], w = hi - lo — one in this block (smear) or the last one before it
// (s0, covering the block's first s0 - from + w + 1 steps); else unknown likewise (s1).
void historically_sync_word(TNode& n, const Reader& c, std::int64_t base, std::int64_t count) {
  const std::int64_t from = base - n.lo;
  const Masks m = read_masks(c, from, count);
  const std::uint64_t steps = low_bits(count);
  const std::uint64_t valid = steps & ~low_bits(-from);  // positions before 0 hold nothing
  const std::uint64_t no_bits = ~(m.yes | m.unk) & valid, unk_bits = m.unk & valid;
  const std::int64_t w = n.hi - n.lo;
  const std::uint64_t no = (smear(no_bits, w) | low_bits(n.s0 - from + w + 1)) & steps;
  const std::uint64_t unk = (smear(unk_bits, w) | low_bits(n.s1 - from + w + 1)) & steps & ~no;
  n.s0 = last_position(no_bits, from, n.s0);
  n.s1 = last_position(unk_bits, from, n.s1);
  push_masks(n, {steps & ~(no | unk), unk}, count);
}

// p S[lo,hi] q over synchronous children, steps [base, base + count) at once (what since_sync
// does a step at a time). The step k = base + t is true iff the last q-true up to k - lo (s2(t))
// lies in [k - hi, ...] and is not before the last p-not-true up to k (s1(t)); with p read at
// base + t and q at from + t, from = base - lo:
//  * s2(t) >= k - hi: a q-true in [from + t - w, from + t], w = hi - lo (as in H);
//  * no p-not-true in (from + t, k]: none among this block's bits (t - lo, t] (a smear), and
//    none before the block (s1_prev) after s2(t);
//  * and none in (s2(t), from + t]: a fill in q's frame from the q-true bits at or after s1_prev,
//    through the positions without a p-not-true (p's bits shifted up by lo), carrying in
//    s2_prev >= s1_prev.
// False iff the same fails for the last q-not-false (s3) and the last p-false (s0); else unknown.
void since_sync_word(TNode& n, const Reader& p, const Reader& q, std::int64_t base,
                     std::int64_t count) {
  const std::int64_t from = base - n.lo, w = n.hi - n.lo;
  const Masks pm = read_masks(p, base, count), qm = read_masks(q, from, count);
  const std::uint64_t steps = low_bits(count);
  const std::uint64_t q_valid = steps & ~low_bits(-from);  // q positions before 0 hold nothing
  const std::uint64_t p_no = ~(pm.yes | pm.unk) & steps, p_not_yes = ~pm.yes & steps;
  const std::uint64_t q_yes = qm.yes & q_valid, q_not_no = (qm.yes | qm.unk) & q_valid;
  auto holds = [&](std::uint64_t qs, std::int64_t q_last, std::uint64_t ps, std::int64_t p_last) {
    const std::uint64_t in_window = smear(qs, w) | low_bits(q_last - from + w + 1);
    const std::uint64_t p_near = n.lo == 0 ? 0 : smear(ps, n.lo - 1);
    const std::uint64_t p_in_q_frame = n.lo < 64 ? ps << n.lo : 0;
    const std::uint64_t seeds = qs & ~low_bits(p_last - from);
    return in_window & ~p_near & fill(seeds, ~p_in_q_frame, q_last >= p_last);
  };
  const std::uint64_t yes = holds(q_yes, n.s2, p_not_yes, n.s1) & steps;
  const std::uint64_t not_no = holds(q_not_no, n.s3, p_no, n.s0) & steps;
  n.s0 = last_position(p_no, base, n.s0);
  n.s1 = last_position(p_not_yes, base, n.s1);
  n.s2 = last_position(q_yes, from, n.s2);
  n.s3 = last_position(q_not_no, from, n.s3);
  push_masks(n, {yes, not_no & ~yes}, count);
}

// G[lo,hi] over a synchronous child, steps [base, base + count) at once (what advance_always
// does, reading the child's verdict for step r = base + t at step t): a false verdict at r
// decides every pending step up to r - lo false, a burst; otherwise the step r - hi closes,
// unknown iff an unknown lies in its window [r - w, r], w = hi - lo (a smear, with the last
// unknown before the block), else true (a false there would have decided it before). The value
// is stored at `done` whether or not a step is decided (that slot holds a verdict older than any
// reader looks back), so that only a burst branches.
//
// One word: steps [base, base + count) are the block's [off, off + count), count <= kWord;
// done_at counts from the block's first step, base - off.
void always_sync_word(TNode& n, const Reader& c, std::int64_t base, std::int64_t count,
                      std::int64_t off) {
  const Masks m = read_masks(c, base, count);
  const std::uint64_t no = low_bits(count) & ~(m.yes | m.unk);
  const std::int64_t w = n.hi - n.lo;
  const std::uint64_t unk_window = smear(m.unk, w) | low_bits(n.s1 - base + w + 1);
  std::int64_t done = n.done;
  for (std::int64_t t = 0; t < count; ++t) {
    const std::int64_t r = base + t;
    const bool no_now = ((no >> t) & 1u) != 0;
    const std::int64_t upto = no_now ? r - n.lo + 1 : r - n.hi + 1;  // decided: [done, upto)
    n.buf[done & n.mask] = static_cast<Truth>(no_now                          ? kNo
                                              : ((unk_window >> t) & 1u) != 0 ? kUnknown
                                                                              : kYes);
    for (std::int64_t j = done + 1; j < upto; ++j) n.buf[j & n.mask] = Truth::no;
    done = std::max(done, upto);
    n.done_at[off + t] = static_cast<std::int32_t>(done - (base - off));
  }
  n.done = done;
  n.s0 = last_position(no, base, n.s0);
  n.s1 = last_position(m.unk, base, n.s1);
  n.r0 = base + count;
}

// The word kernels over a block of up to kBlock steps, one word after the other: f(off, m) for
// the block's steps [off, off + m). Each word goes on from the state the previous one left, as
// the next block would.
template <class F>
void each_word(std::int64_t count, F&& f) {
  for (std::int64_t off = 0; off < count; off += kWord) f(off, std::min(kWord, count - off));
}
void and_sync_block(TNode& n, const Reader& a, const Reader& b, std::int64_t base,
                    std::int64_t count) {
  each_word(count,
            [&](std::int64_t off, std::int64_t m) { and_sync_word(n, a, b, base + off, m); });
}
void xor_sync_block(TNode& n, const Reader& a, const Reader& b, std::int64_t base,
                    std::int64_t count) {
  each_word(count,
            [&](std::int64_t off, std::int64_t m) { xor_sync_word(n, a, b, base + off, m); });
}
void historically_sync_block(TNode& n, const Reader& c, std::int64_t base, std::int64_t count) {
  each_word(count,
            [&](std::int64_t off, std::int64_t m) { historically_sync_word(n, c, base + off, m); });
}
void since_sync_block(TNode& n, const Reader& p, const Reader& q, std::int64_t base,
                      std::int64_t count) {
  each_word(count,
            [&](std::int64_t off, std::int64_t m) { since_sync_word(n, p, q, base + off, m); });
}
void always_sync_block(TNode& n, const Reader& c, std::int64_t base, std::int64_t count) {
  each_word(count,
            [&](std::int64_t off, std::int64_t m) { always_sync_word(n, c, base + off, m, off); });
}

// The 8 verdicts at positions [j, j + 8) of a child's ring, as stored (byte i: position j + i).
std::uint64_t load8(const Reader& r, std::int64_t j) {
  const std::int64_t at = j & r.mask;
  const auto* src = reinterpret_cast<const unsigned char*>(r.buf);
  std::uint64_t x = 0;
  if (at + 8 <= r.mask + 1) {
    std::memcpy(&x, src + at, 8);
  } else {
    for (std::int64_t i = 0; i < 8; ++i) x |= std::uint64_t{src[(j + i) & r.mask]} << (8 * i);
  }
  return x;
}

// The first position from s on, before `end` or just past it, whose stored byte is not
// `decisive` (the byte repeated 8 times): 8 positions a load.
std::int64_t decisive_run_end(const Reader& r, std::int64_t s, std::int64_t end,
                              std::uint64_t decisive) {
  while (s < end) {
    const std::int64_t run = std::countr_zero(load8(r, s) ^ decisive) >> 3;  // 8: all 8 decisive
    s += run;
    if (run < 8) break;
  }
  return s;
}

// AND (kXor: XOR) over operands that may lag, steps [base, base + count) at once (what
// advance_lagging does a step at a time). By the end of step t the positions below the slower
// operand's count (min of the two) are decided; those from there up to the faster one's count
// (the leader's) only while the leader's verdict decides alone (false for AND, unknown for XOR);
// verdicts go in position order, so after step t `done` is the first position from min on where
// the leader is not decisive, at most the leader's count — found 8 positions at a time (a byte
// compare and a count of trailing zeros), no branch per position. (From min, not from the
// previous `done`, if the leader is still the same operand; it is, or min is beyond that `done`.)
// The values of the block's decided positions [done before, done after) are then computed a word
// at a time, as for synchronous operands: where an operand had not emitted a position by the
// block's end (its ring holds an older verdict there), the other one is decisive, and so is the
// result whatever the missing one reads.
//
// With one operand synchronous (its count after step t is t + 1 past base, never below the
// other's), that one always leads, and `done` after step t is min(base + t + 1, next), next the
// first position from the lagging operand's count on where the synchronous one is not decisive.
// `next` stays while that count has not passed it (the positions before it are decisive), so it
// is looked for only then, from that count (not from `done`: no chain of dependent loads).
template <bool kXor>
void lagging_block(TNode& n, const Reader& a, const Reader& b, std::int64_t base,
                   std::int64_t count) {
  constexpr std::uint64_t kBytes = 0x0101010101010101ull;
  const std::uint8_t decisive = kXor ? kUnknown : kNo;
  const std::uint64_t da = through(a.how, decisive) * kBytes,
                      db = through(b.how, decisive) * kBytes;
  const std::int64_t first = n.done;
  std::int64_t done = first;
  if (a.done_at == nullptr || b.done_at == nullptr) {
    const bool a_sync = a.done_at == nullptr;
    const LaggingReader lagging{a_sync ? b : a};
    const Reader sync{a_sync ? a.buf : b.buf, a_sync ? a.mask : b.mask, nullptr, kAsIs};
    const std::uint64_t d = a_sync ? da : db;
    const std::int64_t end = base + count;  // the synchronous operand's count after the block
    std::int64_t next = kNever;
    for (std::int64_t t = 0; t < count; ++t) {
      const std::int64_t known = lagging.avail(base, t);
      if (known > next) next = std::min(decisive_run_end(sync, known, end, d), end);
      done = std::min(base + t + 1, next);
      n.done_at[t] = static_cast<std::int32_t>(done - base);
    }
  } else {
    for (std::int64_t t = 0; t < count; ++t) {
      const std::int64_t pa = a.avail(base, t), pb = b.avail(base, t);
      const bool a_leads = pa >= pb;
      const Reader lead{a_leads ? a.buf : b.buf, a_leads ? a.mask : b.mask, nullptr, kAsIs};
      const std::uint64_t d = a_leads ? da : db;
      const std::int64_t end = std::max(pa, pb);
      // From the slower count, not from `done`, so that the steps do not wait for each other:
      // the positions in between are decided (they were, or both operands are known there).
      std::int64_t s = std::min(pa, pb);
      if (s < end) {
        const std::int64_t run = std::countr_zero(load8(lead, s) ^ d) >> 3;  // 8: all 8 decisive
        s += run;
        // A long run: go on from `done`, never scanning a position twice.
        if (run == 8) s = decisive_run_end(lead, std::max(s, done), end, d);
      }
      done = std::min(s, end);
      n.done_at[t] = static_cast<std::int32_t>(done - base);
    }
  }
  for (std::int64_t c = first; c < done; c += kWord) {
    const std::int64_t m = std::min(kWord, done - c);
    const Masks x = read_masks(a, c, m), y = read_masks(b, c, m);
    push_masks(n, kXor ? xor_masks(x, y) : and_masks(x, y, low_bits(m)), m);
  }
}

// A reference to a compiled subformula: its node, read negated or not.
struct TRef {
  std::uint32_t node = 0;
  bool negated = false;
};

// A FIFO on a power-of-two ring that grows by doubling and never shrinks: unlike std::deque,
// which frees and allocates blocks as it slides, it stops allocating once it has reached the
// longest queue the spec produces (bounded by the formulas' horizons).
template <class T>
class Fifo {
 public:
  bool empty() const { return size_ == 0; }
  const T& front() const { return buf_[head_]; }
  void pop_front() {
    head_ = (head_ + 1) & (buf_.size() - 1);
    --size_;
  }
  void push_back(T v) {
    if (size_ == buf_.size()) grow();
    buf_[(head_ + size_) & (buf_.size() - 1)] = v;
    ++size_;
  }

 private:
  void grow() {
    std::vector<T> bigger(std::max<std::size_t>(8, buf_.size() * 2));
    for (std::size_t i = 0; i < size_; ++i) bigger[i] = buf_[(head_ + i) & (buf_.size() - 1)];
    buf_ = std::move(bigger);
    head_ = 0;
  }
  std::vector<T> buf_;
  std::size_t head_ = 0, size_ = 0;
};

}  // namespace

struct Monitor::Impl {
  const Spec* spec_for_names = nullptr;
  std::vector<InputDecl> inputs;
  std::vector<Sample> held;       // last good value per input
  std::vector<std::int64_t> age;  // steps since the last arrival (kNever: never)
  std::vector<Sample> incol;      // this block's input samples after staleness (input_col)

  std::vector<VNode> vnodes;
  std::vector<Sample> vals;  // the last step's value of each value node
  std::vector<Sample> vcol;  // this block's values of each value node (col)
  // The value node of each input (kNoVnode: none), written by update_inputs directly, and the
  // value nodes eval_values computes (all others, in order).
  std::vector<std::uint32_t> input_vnode;
  std::vector<std::uint32_t> computed_vnodes;
  std::vector<std::unique_ptr<Filter>> filters;
  std::vector<std::uint32_t> call_args;
  std::vector<Sample> scratch;
  std::map<const Expr*, std::uint32_t> vmemo;
  std::map<std::size_t, std::uint32_t> signal_vnode;  // input index → vnode
  std::map<std::uint32_t, std::uint32_t> atom_tnode;  // vnode → atom tnode

  std::vector<TNode> tnodes;  // in topological order: children before their parents
  std::vector<Truth> ring;    // every node's verdict ring, one arena
  struct Run {
    TOp op = TOp::atom;
    std::uint32_t begin = 0, end = 0;  // tnodes[begin, end) all have op
  };
  std::vector<Run> runs;
  std::uint32_t atom_count = 0;       // tnodes[0, atom_count) are the atoms
  std::vector<std::int32_t> done_at;  // every TNode::done_at, one arena
  std::map<const Expr*, TRef> tmemo;
  // Every temporal node by what it computes — (op, c0, read0, c1, read1, lo, hi), the operands of
  // AND / XOR in a fixed order —, so that a subformula written more than once (in one formula or
  // in several) is one node: its verdicts are a function of its operands' verdicts alone.
  std::map<std::array<std::int64_t, 7>, std::uint32_t> tnode_of;

  std::vector<std::uint32_t> formula_top;
  std::vector<std::uint32_t> formula_read;  // how the top node is read: as is or negated
  // How the reporting reads each formula's top node, side by side (set by size_buffers); a
  // synchronous top's done_at is kCountAfter, so that every top has one.
  std::vector<Reader> tops;
  std::vector<std::int64_t> formula_reported;
  std::vector<std::uint32_t> watch_vnode, action_vnode;

  struct Slot {
    std::string id;
    bool bound = false;
    SourceKind kind = SourceKind::formula;
    std::uint32_t source = 0;  // formula index, or vnode
    std::int64_t enable = -1;  // vnode, or -1
    bool latch = false;
    bool latched = false;
    Fifo<std::uint8_t> enable_pending;  // formula kind: enable at steps not yet verdicted
    Fifo<TestResult> ready;
  };
  std::vector<Slot> slots;
  // Per formula: the slots bound to it, ascending (a verdict visits only those, not every slot).
  std::vector<std::vector<std::uint32_t>> formula_slots;
  bool formulas_bound = false;  // some test is bound to a formula
  std::vector<std::string> test_ids;
  std::int64_t next_record = 0;

  std::int64_t k = 0;  // steps taken
  bool finished = false;
  std::vector<FormulaVerdict> verdicts;
  // The verdicts of the current step_block() call so far: verdicts[0, verdict_count). Until the
  // call returns, `verdicts` keeps the entries beyond (the previous call's, or the spare entry),
  // so that sizing it for a block constructs only what the previous call had not.
  std::size_t verdict_count = 0;
  std::vector<TestRecord> records;
  std::vector<std::vector<TestResult>> spare_results;  // storage of records already handed out

  // Without tests every record is empty: `records` keeps them from call to call, this call's
  // being the first record_count (end_records sizes it when the call is done), so that no record
  // is destroyed and constructed again a step.
  std::size_t record_count = 0;

  // Empties `records`, keeping each record's result storage for the next ones.
  void recycle_records() {
    record_count = 0;
    if (slots.empty()) return;
    for (TestRecord& r : records)
      if (r.results.capacity() > 0) spare_results.push_back(std::move(r.results));
    records.clear();
  }
  void end_records() {
    if (slots.empty()) records.resize(record_count);
  }

  // ---- compilation
  std::uint32_t add_v(VNode n) {
    vnodes.push_back(n);
    return static_cast<std::uint32_t>(vnodes.size() - 1);
  }

  std::uint32_t compile_v(const ExprPtr& e) {
    auto it = vmemo.find(e.get());
    if (it != vmemo.end()) return it->second;
    VNode n;
    switch (e->op) {
      case Op::number:
      case Op::boolean:
        n.op = VOp::constant;
        n.c = e->number;
        break;
      case Op::signal: {
        // one value node per signal, however often it is named
        auto s = signal_vnode.find(e->index);
        if (s != signal_vnode.end()) return s->second;
        n.op = VOp::signal;
        n.a = static_cast<std::uint32_t>(e->index);
        const std::uint32_t id = add_v(n);
        signal_vnode.emplace(e->index, id);
        vmemo.emplace(e.get(), id);
        return id;
      }
      case Op::watchpoint: return watch_vnode.at(e->index);
      case Op::actionpoint: return action_vnode.at(e->index);
      case Op::tau: n.op = VOp::tau; break;
      case Op::call: {
        const FilterKind* kind = find_filter(e->name);
        auto made = kind->make(e->params);
        filters.push_back(std::move(*made));
        std::vector<std::uint32_t> args;
        for (const auto& a : e->args) args.push_back(compile_v(a));
        n.op = VOp::call;
        n.filter = static_cast<std::uint32_t>(filters.size() - 1);
        n.first_arg = static_cast<std::uint32_t>(call_args.size());
        n.nargs = static_cast<std::uint32_t>(args.size());
        call_args.insert(call_args.end(), args.begin(), args.end());
        scratch.resize(std::max<std::size_t>(scratch.size(), args.size()));
        break;
      }
      default: {
        static const std::map<Op, VOp> kMap = {
            {Op::neg, VOp::neg},       {Op::add, VOp::add},         {Op::sub, VOp::sub},
            {Op::mul, VOp::mul},       {Op::div, VOp::div},         {Op::abs, VOp::abs},
            {Op::eq, VOp::eq},         {Op::ne, VOp::ne},           {Op::lt, VOp::lt},
            {Op::le, VOp::le},         {Op::gt, VOp::gt},           {Op::ge, VOp::ge},
            {Op::not_op, VOp::not_op}, {Op::and_op, VOp::and_op},   {Op::or_op, VOp::or_op},
            {Op::xor_op, VOp::xor_op}, {Op::implies, VOp::implies}, {Op::iff, VOp::iff}};
        n.op = kMap.at(e->op);
        n.a = compile_v(e->args.at(0));
        if (e->args.size() > 1) n.b = compile_v(e->args[1]);
      }
    }
    std::uint32_t id = add_v(n);
    vmemo.emplace(e.get(), id);
    return id;
  }

  std::uint32_t add_t(TNode n) {
    tnodes.push_back(std::move(n));
    return static_cast<std::uint32_t>(tnodes.size() - 1);
  }

  static std::uint32_t reading(TRef r) { return r.negated ? kNegated : kAsIs; }

  // Compiles a boolean expression into temporal nodes. `!` becomes a negated reference; boolean
  // connectives, even over non-temporal operands, become nodes (synchronous ones when their
  // operands are), so that the value layer only holds the leaves: signals, comparisons,
  // arithmetic, filters, limit checks.
  TRef compile_t(const ExprPtr& e) {
    auto it = tmemo.find(e.get());
    if (it != tmemo.end()) return it->second;
    const bool connective = e->op == Op::not_op || e->op == Op::and_op || e->op == Op::or_op ||
                            e->op == Op::implies || e->op == Op::xor_op || e->op == Op::iff;
    bool operands_bool = true;
    for (const auto& a : e->args) operands_bool = operands_bool && a->is_bool;
    TRef out;
    if (e->op == Op::not_op && operands_bool) {
      const TRef c = compile_t(e->args.at(0));
      out = {c.node, !c.negated};
    } else if (!e->temporal && !(connective && operands_bool)) {
      const std::uint32_t vnode = compile_v(e);
      // one atom per value node: shared subformulas are evaluated once per step
      auto a = atom_tnode.find(vnode);
      if (a != atom_tnode.end()) {
        out = {a->second, false};
      } else {
        TNode n;
        n.op = TOp::atom;
        n.c0 = vnode;
        out = {add_t(std::move(n)), false};
        atom_tnode.emplace(vnode, out.node);
      }
    } else {
      TNode n;
      const TRef a = compile_t(e->args.at(0));
      const TRef b = e->args.size() > 1 ? compile_t(e->args[1]) : TRef{};
      n.c0 = a.node;
      n.c1 = b.node;
      // (op, read a negated, read b negated, result negated)
      auto set = [&](TOp op, bool na, bool nb, bool nout) {
        n.op = op;
        n.read0 = reading({a.node, a.negated != na});
        n.read1 = reading({b.node, b.negated != nb});
        out.negated = nout;
      };
      switch (e->op) {
        case Op::and_op: set(TOp::and_op, false, false, false); break;
        case Op::or_op: set(TOp::and_op, true, true, true); break;
        case Op::implies: set(TOp::and_op, false, true, true); break;
        case Op::xor_op: set(TOp::xor_op, false, false, false); break;
        case Op::iff: set(TOp::xor_op, false, false, true); break;
        case Op::always: set(TOp::always, false, false, false); break;
        case Op::eventually: set(TOp::always, true, false, true); break;
        case Op::until: set(TOp::until, false, false, false); break;
        case Op::release: set(TOp::until, true, true, true); break;
        case Op::historically: set(TOp::historically, false, false, false); break;
        case Op::once: set(TOp::historically, true, false, true); break;
        case Op::since: set(TOp::since, false, false, false); break;
        case Op::trigger: set(TOp::since, true, true, true); break;
        default: assert(false && "non-boolean temporal expression"); break;
      }
      if (!has_two_children(n.op)) n.read1 = kAsIs;
      n.lo = e->lo;
      n.hi = e->hi;
      const TNode& ca = tnodes[n.c0];
      const bool two = has_two_children(n.op);
      const std::int64_t ha = ca.horizon;
      const std::int64_t hb = two ? tnodes[n.c1].horizon : 0;
      const bool children_sync = is_sync(ca.op) && (!two || is_sync(tnodes[n.c1].op));
      switch (n.op) {
        case TOp::always:
          n.horizon = ha + n.hi;
          if (children_sync) n.op = TOp::always_sync;
          break;
        case TOp::until:
          n.horizon = std::max(ha, hb) + n.hi;
          if (children_sync) n.op = TOp::until_sync;
          break;
        case TOp::historically:
          n.horizon = ha;
          if (children_sync) n.op = TOp::historically_sync;
          break;
        case TOp::since:
          n.horizon = std::max(ha, hb);
          if (children_sync) n.op = TOp::since_sync;
          break;
        case TOp::and_op:
          n.horizon = std::max(ha, hb);
          if (children_sync) n.op = TOp::and_sync;
          break;
        case TOp::xor_op:
          n.horizon = std::max(ha, hb);
          if (children_sync) n.op = TOp::xor_sync;
          break;
        default: break;
      }
      const bool commutes = n.op == TOp::and_sync || n.op == TOp::xor_sync || n.op == TOp::and_op ||
                            n.op == TOp::xor_op;
      if (commutes && std::pair(n.c1, n.read1) < std::pair(n.c0, n.read0)) {
        std::swap(n.c0, n.c1);
        std::swap(n.read0, n.read1);
      }
      const std::array<std::int64_t, 7> key = {
          static_cast<std::int64_t>(n.op), n.c0, n.read0, n.c1, n.read1, n.lo, n.hi};
      const auto known = tnode_of.find(key);
      if (known != tnode_of.end()) {
        out.node = known->second;
      } else {
        out.node = add_t(std::move(n));
        tnode_of.emplace(key, out.node);
      }
    }
    tmemo.emplace(e.get(), out);
    return out;
  }

  // Orders the nodes by (level, operator), level = 1 + the children's highest (atoms: 0), and
  // records the runs of equal operators. Children keep coming before their parents, and a step
  // dispatches once per run instead of once per node (an indirect jump the predictor misses
  // often when the operators vary from node to node). Compile-time maps are dropped: they
  // hold the old indices.
  void order_nodes() {
    const std::size_t count = tnodes.size();
    std::vector<std::uint32_t> level(count, 0);
    for (std::size_t i = 0; i < count; ++i) {
      const TNode& n = tnodes[i];
      if (n.op == TOp::atom) continue;
      level[i] = 1 + level[n.c0];
      if (has_two_children(n.op)) level[i] = std::max(level[i], 1 + level[n.c1]);
    }
    std::vector<std::uint32_t> order(count);
    for (std::uint32_t i = 0; i < count; ++i) order[i] = i;
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) {
      return level[a] != level[b] ? level[a] < level[b] : tnodes[a].op < tnodes[b].op;
    });
    std::vector<std::uint32_t> new_index(count);
    for (std::uint32_t i = 0; i < count; ++i) new_index[order[i]] = i;
    std::vector<TNode> sorted;
    sorted.reserve(count);
    for (const std::uint32_t old : order) {
      TNode n = tnodes[old];
      if (n.op != TOp::atom) {
        n.c0 = new_index[n.c0];
        // A unary node's c1 is node 0, an atom (level 0 comes first), as Reader b expects; left
        // as it was, it would name whatever node took index 0's old place.
        n.c1 = has_two_children(n.op) ? new_index[n.c1] : 0;
      }
      sorted.push_back(n);
    }
    tnodes = std::move(sorted);
    for (std::uint32_t& top : formula_top) top = new_index[top];
    tmemo.clear();
    atom_tnode.clear();
    tnode_of.clear();
    runs.clear();
    for (std::uint32_t i = 0; i < count; ++i) {
      if (runs.empty() || runs.back().op != tnodes[i].op) runs.push_back({tnodes[i].op, i, i});
      runs.back().end = i + 1;
    }
    atom_count = !runs.empty() && runs.front().op == TOp::atom ? runs.front().end : 0;
  }

  // Each node keeps as many of its verdicts as its readers may still look at. At the start of
  // step k every node n has emitted its verdicts up to k - 1 - horizon(n) (its horizon bounds
  // how late it decides), and no child has emitted beyond k; so a reader that reads no
  // position older than k - d needs d + 1 entries (+ 1 to spare):
  //  * G reads each child verdict once, in the step it is emitted: d = horizon(child);
  //  * U reads from done + lo on: d = horizon - lo; S reads p from done on: d = horizon;
  //  * H and S (its q) read lo behind their own pending step: d = horizon + lo;
  //  * the boolean connectives read at their own pending step: d = horizon;
  //  * the caller reads every verdict a formula emits in the step it is emitted: d = horizon.
  // A block runs each child through all its steps before the parent reads any (advance_block):
  // kBlock entries more. Returns the rings' size in bytes, and allocates them only when that is
  // at most kMaxStateBytes (a nest of long windows needs about depth^2 / 2 times the window).
  std::size_t size_buffers() {
    auto at_least = [&](std::uint32_t node, std::int64_t need) {
      tnodes[node].need = std::max(tnodes[node].need, need);
    };
    for (std::uint32_t top : formula_top) at_least(top, tnodes[top].horizon + 2);
    for (std::size_t i = tnodes.size(); i-- > 0;) {
      const TNode& n = tnodes[i];
      switch (n.op) {
        case TOp::atom: break;
        case TOp::always:
        case TOp::always_sync: at_least(n.c0, tnodes[n.c0].horizon + 2); break;
        case TOp::until:
        case TOp::until_sync:
          at_least(n.c0, n.horizon - n.lo + 2);
          at_least(n.c1, n.horizon - n.lo + 2);
          break;
        case TOp::since:
        case TOp::since_sync:
          at_least(n.c0, n.horizon + 2);
          at_least(n.c1, n.horizon + n.lo + 2);
          break;
        case TOp::historically:
        case TOp::historically_sync: at_least(n.c0, n.horizon + n.lo + 2); break;
        case TOp::and_sync:
        case TOp::xor_sync:
        case TOp::and_op:
        case TOp::xor_op:
          at_least(n.c0, n.horizon + 2);
          at_least(n.c1, n.horizon + 2);
          break;
      }
    }
    std::size_t total = 0;
    for (TNode& n : tnodes) {
      const auto cap =
          std::bit_ceil(static_cast<std::uint64_t>(std::max<std::int64_t>(n.need, 2) + kBlock));
      n.ring_at = total;
      n.mask = static_cast<std::int64_t>(cap - 1);
      total += cap;
    }
    if (total * sizeof(Truth) > kMaxStateBytes) return total * sizeof(Truth);
    ring.assign(total, Truth::unknown);
    std::size_t lagging = 0;
    for (const TNode& n : tnodes) lagging += is_sync(n.op) ? 0 : 1;
    done_at.assign(lagging * static_cast<std::size_t>(kBlock), 0);
    std::size_t next = 0;
    for (TNode& n : tnodes) {
      n.buf = ring.data() + n.ring_at;
      if (!is_sync(n.op)) {
        assert(n.horizon <= kMaxHorizon);  // Monitor::create
        n.done_at = done_at.data() + next;
        next += static_cast<std::size_t>(kBlock);
      }
    }
    tops.clear();
    for (std::size_t f = 0; f < formula_top.size(); ++f) {
      tops.push_back(reader(formula_top[f], formula_read[f]));
      if (tops.back().done_at == nullptr) tops.back().done_at = kCountAfter.data();
    }
    return total * sizeof(Truth);
  }

  // ---- stage 1: the value layer, one value node after the other over the whole block, as the
  // temporal nodes: vcol holds every value node's samples for the block's steps (and incol the
  // inputs' after staleness), so that each node costs one tight loop, not a dispatch a step.
  Sample* col(std::uint32_t v) { return vcol.data() + static_cast<std::size_t>(v) * kFront; }
  // An input's samples are its value node's column, or (an input only an enable reads) its own.
  Sample* input_col(std::size_t j) {
    return input_vnode[j] != kNoVnode ? col(input_vnode[j]) : incol.data() + j * kFront;
  }

  // Row t of the block is rows[t * stride, (t + 1) * stride); a short row's missing inputs are
  // stale.
  void update_inputs(const Sample* rows, std::size_t stride, std::int64_t count) {
    for (std::size_t j = 0; j < inputs.size(); ++j) {
      Sample* out = input_col(j);
      Sample held_j = held[j];
      std::int64_t age_j = age[j];  // steps since the last arrival (kNever: none valid held)
      const std::int64_t limit = inputs[j].stale_after_steps;
      for (std::int64_t t = 0; t < count; ++t) {
        const Sample s =
            j < stride ? rows[static_cast<std::size_t>(t) * stride + j] : Sample{0, Status::stale};
        if (s.status == Status::ok && !std::isnan(s.value)) {
          held_j = s;
          age_j = 0;
          out[t] = s;
        } else if (s.status == Status::error || s.status == Status::ok) {
          age_j = kNever;  // a NaN: this step is in error, and nothing valid is held afterwards
          out[t] = {0, Status::error};
        } else {
          if (age_j != kNever) ++age_j;
          out[t] = (age_j != kNever && age_j <= limit) ? held_j : Sample{0, Status::stale};
        }
      }
      held[j] = held_j;
      age[j] = age_j;
    }
  }

  void eval_values(std::int64_t base, std::int64_t count) {
    for (const std::uint32_t i : computed_vnodes) {
      VNode& n = vnodes[i];
      Sample* const out = col(i);
      auto each = [&](auto&& f) {
        for (std::int64_t t = 0; t < count; ++t) out[t] = f(t);
      };
      using I = std::int64_t;
      const bool has_a =
          !(n.op == VOp::signal || n.op == VOp::constant || n.op == VOp::tau || n.op == VOp::call);
      const Sample* const a = has_a ? col(n.a) : nullptr;
      const Sample* const b = col(n.b);
      auto binary = [&](auto&& f) {
        each([&](I t) {
          return numeric(f(a[t].value, b[t].value), worst(a[t].status, b[t].status));
        });
      };
      switch (n.op) {
        case VOp::signal: {
          const Sample* in = input_col(n.a);
          each([&](I t) { return in[t]; });
          break;
        }
        case VOp::constant: each([&](I) { return Sample{n.c, Status::ok}; }); break;
        case VOp::tau:
          each([&](I t) { return Sample{static_cast<double>(base + t), Status::ok}; });
          break;
        case VOp::neg: each([&](I t) { return numeric(-a[t].value, a[t].status); }); break;
        case VOp::add: binary([](double x, double y) { return x + y; }); break;
        case VOp::sub: binary([](double x, double y) { return x - y; }); break;
        case VOp::mul: binary([](double x, double y) { return x * y; }); break;
        case VOp::div:
          each([&](I t) {
            const Status s = worst(a[t].status, b[t].status);
            return (s == Status::ok && b[t].value == 0) ? Sample{0, Status::error}
                                                        : numeric(a[t].value / b[t].value, s);
          });
          break;
        case VOp::abs:
          each([&](I t) { return numeric(std::fabs(a[t].value), a[t].status); });
          break;
        case VOp::eq: binary([](double x, double y) { return x == y ? 1.0 : 0.0; }); break;
        case VOp::ne: binary([](double x, double y) { return x != y ? 1.0 : 0.0; }); break;
        case VOp::lt: binary([](double x, double y) { return x < y ? 1.0 : 0.0; }); break;
        case VOp::le: binary([](double x, double y) { return x <= y ? 1.0 : 0.0; }); break;
        case VOp::gt: binary([](double x, double y) { return x > y ? 1.0 : 0.0; }); break;
        case VOp::ge: binary([](double x, double y) { return x >= y ? 1.0 : 0.0; }); break;
        case VOp::not_op: each([&](I t) { return lc_not(a[t]); }); break;
        case VOp::and_op: each([&](I t) { return lc_and(a[t], b[t]); }); break;
        case VOp::or_op: each([&](I t) { return lc_or(a[t], b[t]); }); break;
        case VOp::implies: each([&](I t) { return lc_or(lc_not(a[t]), b[t]); }); break;
        case VOp::xor_op:
          binary([](double x, double y) { return (x != 0) != (y != 0) ? 1.0 : 0.0; });
          break;
        case VOp::iff:
          binary([](double x, double y) { return (x != 0) == (y != 0) ? 1.0 : 0.0; });
          break;
        case VOp::call:
          each([&](I t) {
            for (std::uint32_t j = 0; j < n.nargs; ++j)
              scratch[j] = col(call_args[n.first_arg + j])[t];
            return filters[n.filter]->step(std::span<const Sample>(scratch.data(), n.nargs));
          });
          break;
        case VOp::persist:
          // "TRUE N samples in a row" = the four-valued AND over the last N samples; the
          // samples before the first step count as STALE (a watchpoint starts STALE).
          each([&](I t) {
            const std::int64_t now = base + t;
            if (a[t].status == Status::error) {
              n.last_e = now;
            } else if (a[t].status == Status::stale) {
              n.last_s = now;
            } else if (a[t].value == 0) {
              n.last_f = now;
            }
            const std::int64_t from = now - n.n + 1;
            if (n.last_f >= from) return Sample{0, Status::ok};
            if (n.last_e >= from) return Sample{0, Status::error};
            if (n.last_s >= from || from < 0) return Sample{0, Status::stale};
            return Sample{1, Status::ok};
          });
          break;
      }
    }
  }

  // Stage 1 for steps [base, base + count): inputs, value layer, atoms, what the test slots take
  // from the value layer; `vals` keeps the last step's values (watchpoint_state and friends).
  // In parts of kFront steps, so that the columns stay small. rows_left: the caller's rows from
  // `rows` on, this block's and the later ones. A recorded trace streams through once, from
  // memory, and a part goes straight on to the next (in blocks of 64 the nodes' work came in
  // between, while the hardware prefetcher fetched the next rows): each part first asks for the
  // next part's rows, one prefetch a cache line.
  void front_block(const Sample* rows, std::size_t stride, std::int64_t base, std::int64_t count,
                   std::int64_t rows_left) {
    for (std::int64_t from = 0; from < count; from += kFront) {
      const std::int64_t n = std::min(kFront, count - from);
      const std::size_t next = static_cast<std::size_t>(from + n) * stride;
      const std::size_t next_end =
          static_cast<std::size_t>(std::min(from + n + kFront, rows_left)) * stride;
      for (std::size_t i = next; i < next_end; i += 64 / sizeof(Sample))
        __builtin_prefetch(rows + i);
      front_part(rows + static_cast<std::size_t>(from) * stride, stride, base + from, n);
    }
  }
  void front_part(const Sample* rows, std::size_t stride, std::int64_t base, std::int64_t count) {
    update_inputs(rows, stride, count);
    eval_values(base, count);
    for (std::uint32_t i = 0; i < atom_count; ++i) {
      TNode& n = tnodes[i];
      const Sample* in = col(n.c0);
      for (std::int64_t t = 0; t < count; ++t) n.push(static_cast<std::uint8_t>(truth_of(in[t])));
    }
    for (std::int64_t t = 0; t < count; ++t) slot_inputs(t);
    for (std::uint32_t v = 0; v < vals.size(); ++v) vals[v] = col(v)[count - 1];
  }

  Reader reader(std::uint32_t node, std::uint32_t how) const {
    const TNode& c = tnodes[node];
    return {c.buf, c.mask, c.done_at, how};
  }

  // ---- a block of steps
  //
  // A block runs in three stages. (1) Step by step, the inputs, the value layer and the atoms
  // (staleness and filters are sequential, and there are few of them), and what the test slots
  // take from the value layer. (2) Node by node in topological order, each temporal node over
  // the whole block: its state stays in registers, its children's verdicts are read in order,
  // and it is dispatched once per block, not once per step. A node at step k sees only what its
  // children had emitted by the end of step k (Reader::avail), so it decides exactly what and
  // when a step-at-a-time run decides. (3) Step by step, the verdicts each step decided, into
  // verdicts() and the test results.

  // Stage 2 for steps [base, base + count). kAtEnd: the trace ended after step base (count 1);
  // whatever is still open is decided unknown (synchronous nodes have nothing open). kOne: a
  // block of one step (step(), finish()), compiled without the loop over the block's steps.
  template <bool kAtEnd, bool kOne>
  void advance_block(std::int64_t base, std::int64_t block_steps) {
    const std::int64_t count = kOne ? 1 : block_steps;
    for (const Run& run : runs) {
      // One dispatch per run of equal operators (order_nodes), then node after node, each over
      // the whole block. kSync: the run's nodes are synchronous (no done_at to keep).
      auto each = [&]<bool kSync>(auto&& kernel) {
        for (std::uint32_t i = run.begin; i != run.end; ++i) {
          TNode& n = tnodes[i];
          const Reader a = reader(n.c0, n.read0);
          const Reader b = reader(n.c1, n.read1);  // unary: node 0, never read
          if constexpr (kSync || kOne) {
            for (std::int64_t t = 0; t < count; ++t) {
              kernel(n, a, b, base + t, t);
              if constexpr (!kSync) n.done_at[t] = static_cast<std::int32_t>(n.done - base);
            }
          } else {
            auto over_block = [&](const auto& ra, const auto& rb) {
              Hot h = Hot::of(n);  // the state in registers over the block
              for (std::int64_t t = 0; t < count; ++t) {
                kernel(h, ra, rb, base + t, t);
                n.done_at[t] = static_cast<std::int32_t>(h.done - base);
              }
              h.store(n);
            };
            // Whether each child is synchronous is known here once for the block, so that the
            // kernels' reads of what it had emitted by each step need no test.
            if (a.done_at != nullptr) {
              if (b.done_at != nullptr) {
                over_block(LaggingReader{a}, LaggingReader{b});
              } else {
                over_block(LaggingReader{a}, SyncReader{b});
              }
            } else if (b.done_at != nullptr) {
              over_block(SyncReader{a}, LaggingReader{b});
            } else {
              over_block(SyncReader{a}, SyncReader{b});
            }
          }
        }
      };
      auto sync = [&](auto&& kernel) {
        if (!kAtEnd) each.template operator()<true>(kernel);
      };
      auto lagging = [&](auto&& kernel) { each.template operator()<false>(kernel); };
      // A run with a block kernel for blocks of more than one step; `one` runs a block of one.
      auto by_blocks = [&](auto&& one, auto&& block_kernel) {
        if constexpr (kOne) {
          one();
        } else {
          for (std::uint32_t i = run.begin; i != run.end; ++i) {
            TNode& n = tnodes[i];
            block_kernel(n, reader(n.c0, n.read0), reader(n.c1, n.read1), base, count);
          }
        }
      };
      // Synchronous: the word-parallel kernels; lagging: the block kernels of AND / XOR and of
      // G and U over synchronous operands.
      auto sync_words = [&](auto&& kernel, auto&& block_kernel) {
        by_blocks([&] { sync(kernel); }, block_kernel);
      };
      auto lagging_words = [&](auto&& kernel, auto&& block_kernel) {
        by_blocks([&] { lagging(kernel); }, block_kernel);
      };
      using R = const Reader&;
      using I = std::int64_t;
      // G a step at a time: over any child, and over a synchronous one in a block of one.
      auto always_step = [base](auto& n, const auto& a, const auto&, I k, I t) {
        advance_always<kAtEnd>(n, a, a.avail(base, t), k);
      };
      switch (run.op) {
        case TOp::atom: break;  // stage 1 pushed them
        case TOp::and_sync:
          sync_words([](TNode& n, R a, R b, I k, I) { n.push(and_bytes(a.at(k), b.at(k))); },
                     and_sync_block);
          break;
        case TOp::xor_sync:
          sync_words([](TNode& n, R a, R b, I k, I) { n.push(xor_bytes(a.at(k), b.at(k))); },
                     xor_sync_block);
          break;
        case TOp::historically_sync:
          sync_words([](TNode& n, R a, R, I k, I) { historically_sync(n, a, k); },
                     [](TNode& n, R a, R, I b, I c) { historically_sync_block(n, a, b, c); });
          break;
        case TOp::since_sync:
          sync_words([](TNode& n, R a, R b, I k, I) { since_sync(n, a, b, k); }, since_sync_block);
          break;
        case TOp::and_op:
          lagging_words(
              [base](auto& n, R a, R b, I k, I t) {
                advance_lagging<and_bytes, kNo, kUnknown>(n, a, a.avail(base, t), b,
                                                          b.avail(base, t), k);
              },
              lagging_block<false>);
          break;
        case TOp::xor_op:
          lagging_words(
              [base](auto& n, R a, R b, I k, I t) {
                advance_lagging<xor_bytes, kUnknown, kNo>(n, a, a.avail(base, t), b,
                                                          b.avail(base, t), k);
              },
              lagging_block<true>);
          break;
        case TOp::always: lagging(always_step); break;
        case TOp::always_sync:
          lagging_words(always_step,
                        [](TNode& n, R a, R, I b, I c) { always_sync_block(n, a, b, c); });
          break;
        case TOp::until:
          lagging([base](auto& n, const auto& a, const auto& b, I k, I t) {
            advance_until<kAtEnd>(n, a, a.avail(base, t), b, b.avail(base, t), k);
          });
          break;
        case TOp::until_sync:
          lagging_words(
              [](auto& n, R a, R b, I k, I) {
                if (kAtEnd) {
                  advance_until<true>(n, a, k + 1, b, k + 1, k);
                } else {
                  advance_until_sync(n, a, b, k);
                }
              },
              until_sync_block);
          break;
        case TOp::historically:
          lagging([base](auto& n, const auto& a, const auto&, I k, I t) {
            advance_historically(n, a, a.avail(base, t), k);
          });
          break;
        case TOp::since:
          lagging([base](auto& n, const auto& a, const auto& b, I k, I t) {
            advance_since(n, a, a.avail(base, t), b, b.avail(base, t), k);
          });
          break;
      }
    }
  }

  // The kernels: one step k of one node, given what each child had emitted by then (pa, pb).

  // H[lo,hi] over a synchronous child, in O(1) a step (R2U2's last-time counters): s0 / s1 are
  // the last positions of a false / unknown child verdict. The window [k - hi, k - lo] is false
  // if it holds the last false, else unknown if it holds the last unknown, else true — also
  // when it is empty (k < lo), since no position is then recorded.
  static void historically_sync(TNode& n, const Reader& c, std::int64_t k) {
    const std::int64_t newest = k - n.lo;  // the child verdict entering the window
    if (newest >= 0) {
      const std::uint8_t v = c.at(newest);
      n.s0 = v == kNo ? newest : n.s0;
      n.s1 = v == kUnknown ? newest : n.s1;
    }
    const std::int64_t oldest = k - n.hi;  // below 0 near the start: the window is clipped
    n.push(n.s0 >= oldest ? kNo : (n.s1 >= oldest ? kUnknown : kYes));
  }

  // p S[lo,hi] q over synchronous children, in O(1) a step: some j in [k - hi, k - lo] with q(j)
  // and p on (j, k]. s0 / s1: last p false / not true (up to k); s2 / s3: last q true / not
  // false (up to k - lo). True iff the last q-true is in the window and not before the last
  // p-not-true; false iff the last q-not-false is before the window or before the last p-false;
  // else unknown. An empty window (k < lo) has no q position: false.
  static void since_sync(TNode& n, const Reader& p, const Reader& q, std::int64_t k) {
    const std::uint8_t pv = p.at(k);
    n.s0 = pv == kNo ? k : n.s0;
    n.s1 = pv != kYes ? k : n.s1;
    const std::int64_t newest = k - n.lo;
    if (newest >= 0) {
      const std::uint8_t qv = q.at(newest);
      n.s2 = qv == kYes ? newest : n.s2;
      n.s3 = qv != kNo ? newest : n.s3;
    }
    const std::int64_t oldest = std::max<std::int64_t>(0, k - n.hi);
    n.push(n.s2 >= std::max(oldest, n.s1) ? kYes : n.s3 < std::max(oldest, n.s0) ? kNo : kUnknown);
  }

  // A binary connective over operands that may lag (a future-time operand): the verdict for step
  // i comes when both operands are known, or earlier when the one known operand already decides
  // it (kDecisive: false for AND, unknown for XOR). A missing operand reads kMissing, chosen so
  // that it never looks decisive.
  template <std::uint8_t (*Combine)(std::uint8_t, std::uint8_t), std::uint8_t kDecisive,
            std::uint8_t kMissing>
  static void advance_lagging(auto& n, const Reader& a, std::int64_t pa, const Reader& b,
                              std::int64_t pb, std::int64_t k) {
    while (n.done <= k) {
      const std::int64_t i = n.done;
      const bool ka = i < pa, kb = i < pb;
      const std::uint8_t va = ka ? a.at(i) : kMissing;
      const std::uint8_t vb = kb ? b.at(i) : kMissing;
      if (ka && kb) {
        n.push(Combine(va, vb));
      } else if (va == kDecisive || vb == kDecisive) {
        n.push(kDecisive);
      } else {
        return;
      }
    }
  }

  // G[lo,hi] (F through negated reads). Each child verdict is read once, in order; s0 / s1: the
  // last positions read whose verdict was false / unknown. A false verdict at r decides every
  // pending step up to r - lo at once; otherwise step r - hi is decided when r completes its
  // window.
  template <bool kAtEnd>
  static void advance_always(auto& n, const Reader& c, std::int64_t pc, std::int64_t k) {
    for (std::int64_t r = n.r0; r < pc; ++r) {
      if (c.reads(r, kNo)) {
        n.s0 = r;
        while (n.done <= r - n.lo) n.push(kNo);
      }
      n.s1 = c.reads(r, kUnknown) ? r : n.s1;
      const std::int64_t close = r - n.hi;  // this step's window is now complete
      if (close == n.done) {                // (done >= 0, so close >= 0 here)
        const std::int64_t from = close + n.lo;
        n.push(n.s0 >= from ? kNo : (n.s1 >= from ? kUnknown : kYes));
      }
    }
    n.r0 = pc;
    if (kAtEnd)
      while (n.done <= k) n.push(kUnknown);
  }

  // p U[lo,hi] q (R through negated reads): for step i, with x = i + lo, first positions ≥ x
  // among the known operand values of: p false (r0), p not true (r1), q true (s2), q not false
  // (s3). Each pointer only moves forward, so every operand value is scanned a bounded number
  // of times.
  template <bool kAtEnd>
  static void advance_until(auto& n, const Reader& p, std::int64_t P, const Reader& q,
                            std::int64_t Q, std::int64_t k) {
    while (n.done <= k) {
      const std::int64_t i = n.done;
      const std::int64_t x = i + n.lo, hi = i + n.hi;
      if (!kAtEnd) {
        // Without q known at x, no rule below holds (s2, s3 and lim are all >= x); without p
        // known at x (r0 = r1 = x), only a q-true at x decides (true) before q is known over the
        // whole window. The step waits then, and the cursors with it (they only resume scans).
        if (Q <= x) return;
        if (P <= x) {
          if (q.reads(x, kYes)) {
            n.push(kYes);
            continue;
          }
          if (Q <= hi) return;
        }
      }
      // Decided true: a known q-true with p known true before it (r1 and s2 only: the other
      // two cursors wait, as they only resume scans). Decided false: q known false up to the
      // first known p-false (or hi). Decided unknown: some term is at least unknown whatever the
      // missing values are, and none can become true.
      n.r1 = std::max(n.r1, x);
      while (n.r1 < P && p.reads(n.r1, kYes)) ++n.r1;
      n.s2 = std::max(n.s2, x);
      while (n.s2 < Q && !q.reads(n.s2, kYes)) ++n.s2;
      if (n.s2 < Q && n.s2 <= hi && n.r1 >= n.s2) {
        n.push(kYes);
        continue;
      }
      n.r0 = std::max(n.r0, x);
      while (n.r0 < P && !p.reads(n.r0, kNo)) ++n.r0;
      n.s3 = std::max(n.s3, x);
      while (n.s3 < Q && q.reads(n.s3, kNo)) ++n.s3;
      std::uint8_t out;
      const std::int64_t lim = n.r0 < P ? std::min(hi, n.r0) : hi;
      const std::int64_t lim_true = n.r1 < P ? std::min(hi, n.r1) : hi;
      if (lim < Q && n.s3 > lim) {
        out = kNo;
      } else if ((n.s3 < Q && n.s3 <= hi && n.r0 >= n.s3 && n.s2 > lim_true) || kAtEnd) {
        out = kUnknown;
      } else {
        return;
      }
      n.push(out);
    }
  }

  // p U[lo,hi] q over synchronous operands, whose values up to k are all known at step k. While
  // no operand value since the window of the first pending step opened (done + lo) is unknown,
  // the pending steps whose windows have opened (i ≤ k - lo) all share one fate: none has met
  // a q-true or a p-false yet (else it would have been decided), so q true at k decides them
  // all true, else p false at k decides them all false, else the step whose window closes at k
  // is false. That is what advance_until decides, and when, without its four cursors; with an
  // unknown value in reach, advance_until does the work (its cursors stay valid meanwhile:
  // each is a position from which scanning resumes, nothing before it being an event).
  // last_unknown: the last position where p or q was unknown.
  static void advance_until_sync(auto& n, const Reader& p, const Reader& q, std::int64_t k) {
    const std::uint8_t pv = p.at(k), qv = q.at(k);
    n.last_unknown = (pv == kUnknown || qv == kUnknown) ? k : n.last_unknown;
    if (n.last_unknown >= n.done + n.lo) {
      advance_until<false>(n, p, k + 1, q, k + 1, k);
      return;
    }
    const std::int64_t opened = k - n.lo;  // the last step whose window has opened
    if (qv == kYes) {
      while (n.done <= opened) n.push(kYes);
    } else if (pv == kNo) {
      while (n.done <= opened) n.push(kNo);
    } else if (n.done == k - n.hi) {
      n.push(kNo);
    }
  }

  // advance_until_sync for steps [base, base + count) at once: the operands' verdicts as masks,
  // and while no unknown is in reach the pending steps' shared fate with the value stored at
  // `done` unconditionally (as in always_sync_block), so that only a burst branches.
  // One word of the block, as always_sync_word.
  static void until_sync_word(TNode& n, const Reader& p, const Reader& q, std::int64_t base,
                              std::int64_t count, std::int64_t off) {
    const Masks pm = read_masks(p, base, count), qm = read_masks(q, base, count);
    const std::uint64_t unk = pm.unk | qm.unk;
    const std::uint64_t decides = qm.yes | (low_bits(count) & ~(pm.yes | pm.unk));  // q or !p
    for (std::int64_t t = 0; t < count; ++t) {
      const std::int64_t k = base + t;
      n.last_unknown = ((unk >> t) & 1u) != 0 ? k : n.last_unknown;
      if (n.last_unknown >= n.done + n.lo) {
        advance_until<false>(n, p, k + 1, q, k + 1, k);
      } else {
        const bool now = ((decides >> t) & 1u) != 0;
        const Truth v = ((qm.yes >> t) & 1u) != 0 ? Truth::yes : Truth::no;
        const std::int64_t upto = now ? k - n.lo + 1 : k - n.hi + 1;  // decided: [done, upto)
        n.buf[n.done & n.mask] = v;
        for (std::int64_t j = n.done + 1; j < upto; ++j) n.buf[j & n.mask] = v;
        n.done = std::max(n.done, upto);
      }
      n.done_at[off + t] = static_cast<std::int32_t>(n.done - (base - off));
    }
  }

  static void until_sync_block(TNode& n, const Reader& p, const Reader& q, std::int64_t base,
                               std::int64_t count) {
    each_word(count, [&](std::int64_t off, std::int64_t m) {
      until_sync_word(n, p, q, base + off, m, off);
    });
  }

  // H[lo,hi] (O through negated reads) over a child that may lag. r0: next child position to
  // read (never beyond i - lo); s0: last position read that was false; s1: last unknown.
  static void advance_historically(auto& n, const Reader& c, std::int64_t pc, std::int64_t k) {
    while (n.done <= k) {
      const std::int64_t i = n.done;
      const std::int64_t last = i - n.lo;
      if (last < 0) {  // empty window: H true
        n.push(kYes);
        continue;
      }
      const std::int64_t first = std::max<std::int64_t>(0, i - n.hi);
      while (n.r0 <= last && n.r0 < pc) {
        if (c.reads(n.r0, kNo)) n.s0 = n.r0;
        if (c.reads(n.r0, kUnknown)) n.s1 = n.r0;
        ++n.r0;
      }
      if (n.s0 >= first) {
        n.push(kNo);
      } else if (n.r0 > last) {
        n.push(n.s1 >= first ? kUnknown : kYes);
      } else {
        return;
      }
    }
  }

  // p S[lo,hi] q (T through negated reads) over children that may lag: some j in
  // [i-hi, i-lo] with q(j) and p on (j, i]. r0 reads p up to i, r1 reads q up to i - lo;
  // s0 last p false, s1 last p not true, s2 last q true, s3 last q not false.
  static void advance_since(auto& n, const Reader& p, std::int64_t P, const Reader& q,
                            std::int64_t Q, std::int64_t k) {
    while (n.done <= k) {
      const std::int64_t i = n.done;
      const std::int64_t last = i - n.lo;
      while (n.r0 <= i && n.r0 < P) {
        if (p.reads(n.r0, kNo)) n.s0 = n.r0;
        if (!p.reads(n.r0, kYes)) n.s1 = n.r0;
        ++n.r0;
      }
      while (n.r1 <= last && n.r1 < Q) {
        if (q.reads(n.r1, kYes)) n.s2 = n.r1;
        if (!q.reads(n.r1, kNo)) n.s3 = n.r1;
        ++n.r1;
      }
      std::uint8_t out;
      const std::int64_t first = std::max<std::int64_t>(0, i - n.hi);
      const std::int64_t low = std::max(first, n.s0);
      if (last < 0) {
        out = kNo;
      } else if ((n.r0 > i || n.s2 >= i) && n.s2 >= std::max(first, n.s1)) {
        // p is needed on (j, i] only: nothing when the witness is step i itself
        out = kYes;
      } else if (low > last || (n.r1 > last && n.s3 < low)) {
        out = kNo;
      } else if ((n.r0 > i || n.s3 >= i) && n.s3 >= low &&
                 (std::max(first, n.s1) > last || (n.r1 > last && n.s2 < std::max(first, n.s1)))) {
        // some term is at least unknown whatever the missing values are, none can become true
        out = kUnknown;
      } else {
        return;
      }
      n.push(out);
    }
  }

  // Stage 3 for steps [base, base + count): the verdicts each step decided, in the order and
  // with the decision step a step-at-a-time run reports them; then the test results. at_end:
  // the verdicts finish() decides (base = the last step, count 1), stamped with steps().
  // kInPlace (blocks of more than one step): the verdicts are written in place, the block's
  // count being known before (each formula's count after the block's last step), and each
  // formula's first verdict of a step is written whether or not there is one and kept only if
  // there is (most formula-steps decide zero or one verdict: no branch on that), into one spare
  // entry at the end; the vector only grows here (verdict_count), so that the entries the
  // previous call left are overwritten, not constructed again. A block of one step appends them
  // (sizing the vector twice a step costs more than it saves there).
  template <bool kInPlace>
  void report_block(std::int64_t base, std::int64_t count, bool at_end) {
    std::size_t w = verdict_count;
    if constexpr (kInPlace) {
      std::size_t total = 0;
      for (std::size_t f = 0; f < tops.size(); ++f)
        total += static_cast<std::size_t>(base + tops[f].done_at[count - 1] - formula_reported[f]);
      verdicts.resize(std::max(verdicts.size(), w + total + 1));
    } else {
      verdicts.resize(w);
    }
    for (std::int64_t t = 0; t < count; ++t) {
      const std::int64_t decided = base + t + (at_end ? 1 : 0);
      const std::size_t first = w;
      for (std::size_t f = 0; f < tops.size(); ++f) {
        const Reader& top = tops[f];
        const std::int64_t done = base + top.done_at[t];  // never null here: no branch
        auto verdict = [&](std::int64_t s) {
          return FormulaVerdict{.formula = static_cast<std::uint32_t>(f),
                                .truth = static_cast<Truth>(top.at(s)),
                                .step = s,
                                .decided = decided};
        };
        std::int64_t s = formula_reported[f];
        if constexpr (kInPlace) {
          verdicts[w] = verdict(s);
          w += s < done ? 1 : 0;
          for (++s; s < done; ++s) verdicts[w++] = verdict(s);
        } else {
          for (; s < done; ++s) verdicts.push_back(verdict(s));
          w = verdicts.size();
        }
        formula_reported[f] = done;
      }
      if (!slots.empty()) slot_verdicts(first, w, base + t + 1, decided);
    }
    verdict_count = w;
    // No tests: every step's record is complete (and empty) at that step.
    if (slots.empty() && !at_end) {
      assert(next_record == base);
      const std::size_t end = record_count + static_cast<std::size_t>(count);
      if (records.size() < end) records.resize(end);
      for (std::size_t r = record_count; r < end; ++r) {
        records[r].step = next_record;
        records[r].decided = next_record++;
      }
      record_count = end;
    }
  }

  // Runs `count` steps; row t is rows[t * stride, (t + 1) * stride).
  void run_steps(const Sample* rows, std::size_t stride, std::int64_t count) {
    for (std::int64_t from = 0; from < count; from += kBlock) {
      const std::int64_t n = std::min(kBlock, count - from);
      const std::int64_t base = k;
      front_block(rows + static_cast<std::size_t>(from) * stride, stride, base, n, count - from);
      k = base + n;
      if (n == 1) {
        advance_block<false, true>(base, 1);
        report_block<false>(base, 1, false);
      } else {
        advance_block<false, false>(base, n);
        report_block<true>(base, n, false);
      }
    }
  }

  static TestResult from_lc(Sample s) {
    const LcState st = lc_state(s);
    return st == LcState::true_state    ? TestResult::fail
           : st == LcState::false_state ? TestResult::pass
                                        : TestResult::unknown;
  }
  static void add_result(Slot& slot, TestResult r) {
    if (slot.latch && slot.latched) r = TestResult::fail;
    if (slot.latch && r == TestResult::fail) slot.latched = true;
    slot.ready.push_back(r);
  }

  // What the test slots take from this step's value layer: the result of a limit-check test,
  // the enable of a formula test (kept until the formula's verdict for this step comes).
  void slot_inputs(std::int64_t t) {
    for (Slot& slot : slots) {
      const bool enabled = slot.enable < 0 ||
                           truth_of(col(static_cast<std::uint32_t>(slot.enable))[t]) == Truth::yes;
      if (!slot.bound) {
        add_result(slot, TestResult::unknown);
      } else if (slot.kind != SourceKind::formula) {
        add_result(slot, enabled ? from_lc(col(slot.source)[t]) : TestResult::unknown);
      } else {
        slot.enable_pending.push_back(enabled ? 1 : 0);
      }
    }
  }

  // Turns verdicts[first, end) into results of the tests bound to them, then hands out the
  // records of steps before `upto` that are complete, stamped `decided`.
  void slot_verdicts(std::size_t first, std::size_t end, std::int64_t upto, std::int64_t decided) {
    for (std::size_t vi = first; formulas_bound && vi < end; ++vi) {
      const FormulaVerdict& v = verdicts[vi];
      for (const std::uint32_t si : formula_slots[v.formula]) {  // the tests bound to it
        Slot& slot = slots[si];
        const bool enabled = slot.enable_pending.front() != 0;
        slot.enable_pending.pop_front();
        TestResult r = !enabled                ? TestResult::unknown
                       : v.truth == Truth::yes ? TestResult::pass
                       : v.truth == Truth::no  ? TestResult::fail
                                               : TestResult::unknown;
        add_result(slot, r);
      }
    }
    while (next_record < upto) {
      bool complete = true;
      for (const Slot& slot : slots) complete = complete && !slot.ready.empty();
      if (!complete) break;
      TestRecord rec;
      rec.step = next_record++;
      rec.decided = decided;
      if (!spare_results.empty()) {  // the storage of a record handed out before: no allocation
        rec.results = std::move(spare_results.back());
        spare_results.pop_back();
        rec.results.clear();
      }
      rec.results.reserve(slots.size());
      for (Slot& slot : slots) {
        rec.results.push_back(slot.ready.front());
        slot.ready.pop_front();
      }
      records.push_back(std::move(rec));
    }
  }
};

core::Diagnostics validate_bindings(const Spec& spec, const fml::CompiledModel& model) {
  core::Diagnostics diag;
  std::vector<std::string> ids;
  for (const auto& t : model.tests) ids.push_back(t.id);
  for (const Binding& b : spec.bindings) {
    const std::size_t ti = model.test_index(b.test_id);
    if (ti == fml::kNone || ti >= model.tests.size()) {
      diag.error(b.where, fmt::format("the model has no test '{}'", b.test_id),
                 core::did_you_mean(b.test_id, ids));
      continue;
    }
    const fml::TestInfo& test = model.tests[ti];
    if (!test.active) {
      if (b.enable_name)
        diag.warning(b.where, fmt::format("test '{}' is passive, yet 'while {}' limits it",
                                          b.test_id, *b.enable_name));
      continue;
    }
    if (b.enable_name) continue;
    std::vector<std::string> candidates;
    for (const auto& ref : model.refinements)
      for (const auto& proc : ref.procedures)
        for (std::size_t e : proc.enables)
          if (e == ti) candidates.push_back("ad_active_" + proc.id);
    bool found = false;
    for (const auto& c : candidates) {
      auto in = spec.input_index(c);
      if (in && spec.inputs[*in].type == SignalType::boolean) found = true;
    }
    if (!found)
      diag.error(b.where,
                 fmt::format("active test '{}' runs only during its procedure: write 'while "
                             "SIGNAL', or declare the bool input {}",
                             b.test_id,
                             candidates.empty() ? std::string("ad_active_<procedure>")
                                                : fmt::format("'{}'", candidates.front())));
  }
  return diag;
}

core::Result<Monitor> Monitor::create(const Spec& spec, const fml::CompiledModel* model) {
  auto impl = std::make_unique<Impl>();
  Impl& m = *impl;
  if (model) {
    core::Diagnostics diag = validate_bindings(spec, *model);
    if (diag.has_errors())
      return core::fail(core::ErrorKind::invalid,
                        fmt::format("{}: the test bindings do not match the model", spec.file),
                        std::move(diag));
  }
  m.inputs = spec.inputs;
  m.held.assign(spec.inputs.size(), Sample{});
  m.age.assign(spec.inputs.size(), kNever);
  m.incol.assign(spec.inputs.size() * static_cast<std::size_t>(kFront), Sample{});
  for (const auto& w : spec.watchpoints) m.watch_vnode.push_back(m.compile_v(w.expr));
  for (const auto& a : spec.actionpoints) {
    const std::uint32_t body = m.compile_v(a.expr);
    if (a.persist <= 1) {
      m.action_vnode.push_back(body);
    } else {
      VNode p;
      p.op = VOp::persist;
      p.a = body;
      p.n = a.persist;
      m.action_vnode.push_back(m.add_v(p));
    }
  }
  core::Diagnostics too_far;
  for (const auto& f : spec.formulas) {
    const TRef top = m.compile_t(f.expr);
    m.formula_top.push_back(top.node);
    m.formula_read.push_back(Impl::reading(top));
    if (const std::int64_t h = m.tnodes[top.node].horizon; h > kMaxHorizon)
      too_far.error(f.where, fmt::format("formula {} looks {} steps ahead; a monitor looks at "
                                         "most {} steps ahead",
                                         f.label, h, kMaxHorizon));
  }
  if (too_far.has_errors())
    return core::fail(
        core::ErrorKind::invalid,
        fmt::format("{}: a formula looks further ahead than a monitor can", spec.file),
        std::move(too_far));
  m.formula_reported.assign(spec.formulas.size(), 0);
  // Tests: with a model every model test, in model order; else the bound tests.
  auto slot_for = [&](const Binding& b) {
    Impl::Slot s;
    s.id = b.test_id;
    s.bound = true;
    s.kind = b.kind;
    s.source = b.kind == SourceKind::formula      ? static_cast<std::uint32_t>(b.source)
               : b.kind == SourceKind::watchpoint ? m.watch_vnode[b.source]
                                                  : m.action_vnode[b.source];
    if (b.enable) s.enable = m.compile_v(b.enable);
    s.latch = b.latch;
    return s;
  };
  if (model) {
    for (std::size_t ti = 0; ti < model->tests.size(); ++ti) {
      const auto& t = model->tests[ti];
      Impl::Slot s;
      s.id = t.id;
      for (const Binding& b : spec.bindings)
        if (b.test_id == t.id) s = slot_for(b);
      s.latch = s.latch || t.latching;
      if (s.bound && t.active && s.enable < 0) {
        for (const auto& ref : model->refinements)
          for (const auto& proc : ref.procedures)
            for (std::size_t e : proc.enables)
              if (e == ti && s.enable < 0) {
                auto in = spec.input_index("ad_active_" + proc.id);
                if (in && spec.inputs[*in].type == SignalType::boolean) {
                  VNode v;
                  v.op = VOp::signal;
                  v.a = static_cast<std::uint32_t>(*in);
                  s.enable = m.add_v(v);
                }
              }
      }
      m.slots.push_back(std::move(s));
    }
  } else {
    for (const Binding& b : spec.bindings) m.slots.push_back(slot_for(b));
  }
  for (const auto& s : m.slots) m.test_ids.push_back(s.id);
  m.formula_slots.assign(spec.formulas.size(), {});
  for (std::size_t i = 0; i < m.slots.size(); ++i)
    if (m.slots[i].bound && m.slots[i].kind == SourceKind::formula) {
      m.formula_slots[m.slots[i].source].push_back(static_cast<std::uint32_t>(i));
      m.formulas_bound = true;
    }
  m.vals.assign(m.vnodes.size(), Sample{});
  m.vcol.assign(m.vnodes.size() * static_cast<std::size_t>(kFront), Sample{});
  m.input_vnode.assign(spec.inputs.size(), kNoVnode);
  for (const auto& [input, vnode] : m.signal_vnode) m.input_vnode[input] = vnode;
  for (std::uint32_t i = 0; i < m.vnodes.size(); ++i)
    if (!(m.vnodes[i].op == VOp::signal && m.input_vnode[m.vnodes[i].a] == i))
      m.computed_vnodes.push_back(i);
  m.order_nodes();
  if (const std::size_t bytes = m.size_buffers(); bytes > kMaxStateBytes)
    return core::fail(core::ErrorKind::invalid,
                      fmt::format("{}: the formulas' windows need {} MiB of state, more than the "
                                  "{} MiB a monitor takes (shorten the intervals or the nesting)",
                                  spec.file, bytes >> 20, kMaxStateBytes >> 20));
  return Monitor(std::move(impl));
}

Monitor::Monitor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Monitor::Monitor(Monitor&&) noexcept = default;
Monitor& Monitor::operator=(Monitor&&) noexcept = default;
Monitor::~Monitor() = default;

void Monitor::step(std::span<const Sample> inputs) {
  Impl& m = *impl_;
  assert(!m.finished);
  m.verdicts.clear();
  m.verdict_count = 0;
  m.recycle_records();
  m.run_steps(inputs.data(), inputs.size(), 1);
  m.end_records();
}

void Monitor::step_block(std::span<const Sample> rows, std::size_t count) {
  Impl& m = *impl_;
  assert(!m.finished);
  assert(count == 0 || rows.size() % count == 0);
  m.verdict_count = 0;
  m.recycle_records();
  if (count == 0) {
    m.verdicts.clear();
    m.end_records();
    return;
  }
  m.run_steps(rows.data(), rows.size() / count, static_cast<std::int64_t>(count));
  m.verdicts.resize(m.verdict_count);
  m.end_records();
}

void Monitor::finish() {
  Impl& m = *impl_;
  m.verdicts.clear();
  m.verdict_count = 0;
  m.recycle_records();
  m.end_records();
  if (m.finished) return;
  m.finished = true;
  if (m.k > 0) {  // a block of one at the last step, deciding what is open
    m.advance_block<true, true>(m.k - 1, 1);
    m.report_block<false>(m.k - 1, 1, true);
  }
}

std::int64_t Monitor::steps() const { return impl_->k; }
const std::vector<FormulaVerdict>& Monitor::verdicts() const { return impl_->verdicts; }
const std::vector<TestRecord>& Monitor::test_records() const { return impl_->records; }
LcState Monitor::watchpoint_state(std::size_t i) const {
  return lc_state(impl_->vals[impl_->watch_vnode.at(i)]);
}
LcState Monitor::actionpoint_state(std::size_t i) const {
  return lc_state(impl_->vals[impl_->action_vnode.at(i)]);
}
const std::vector<std::string>& Monitor::test_ids() const { return impl_->test_ids; }
std::int64_t Monitor::horizon(std::size_t formula) const {
  return impl_->tnodes[impl_->formula_top.at(formula)].horizon;
}

std::size_t Monitor::formula_memory_bytes(std::size_t formula) const {
  const Impl& m = *impl_;
  std::vector<bool> seen(m.tnodes.size(), false);
  std::vector<std::uint32_t> stack{m.formula_top.at(formula)};
  std::size_t bytes = 0;
  while (!stack.empty()) {
    const std::uint32_t i = stack.back();
    stack.pop_back();
    if (seen[i]) continue;
    seen[i] = true;
    const TNode& n = m.tnodes[i];
    bytes += sizeof(TNode) + static_cast<std::size_t>(n.mask + 1);
    if (n.done_at != nullptr) bytes += static_cast<std::size_t>(kBlock) * sizeof(std::int32_t);
    if (n.op == TOp::atom) {
      bytes += sizeof(VNode);
      continue;
    }
    stack.push_back(n.c0);
    if (has_two_children(n.op)) stack.push_back(n.c1);
  }
  return bytes;
}

}  // namespace haven::monitor
