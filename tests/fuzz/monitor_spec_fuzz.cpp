// fuzz-depends: monitor fml core
// The monitor spec parser on arbitrary bytes: a spec or located errors, never a crash. Specs
// that parse (with small horizons) are also compiled and run over 70 steps (across the engine's
// 64-step blocks) twice: one step() at a time and by step_block() in uneven blocks; the two must
// report the same verdicts and test records, decided at the same steps.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "haven/monitor/monitor.hpp"
#include "haven/monitor/parse.hpp"

namespace {
std::uint64_t largest_bound(const haven::monitor::Expr& e) {
  std::uint64_t sum = e.hi;
  std::uint64_t child = 0;
  for (const auto& a : e.args) child = std::max(child, largest_bound(*a));
  return sum + child;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  auto spec = haven::monitor::parse_spec(text, "fuzz.c2po");
  if (!spec) {
    if (spec.error().details.items().empty()) __builtin_trap();
    return 0;
  }
  for (const auto& f : spec->formulas)
    if (largest_bound(*f.expr) > 4096) return 0;  // keep memory small; bounds are tested elsewhere
  auto monitor = haven::monitor::Monitor::create(*spec);
  if (!monitor) return 0;
  auto batch = haven::monitor::Monitor::create(*spec);
  if (!batch) __builtin_trap();  // the same spec compiled a second time
  constexpr int kSteps = 70;
  const std::size_t width = spec->inputs.size();
  std::vector<haven::monitor::Sample> rows(width * kSteps);
  for (int step = 0; step < kSteps; ++step)
    for (std::size_t j = 0; j < width; ++j)
      rows[step * width + j] = {
          static_cast<double>((step * 7 + j + size) % 3),
          step % 4 == 3 ? haven::monitor::Status::stale : haven::monitor::Status::ok};
  std::vector<haven::monitor::FormulaVerdict> one_by_one, blocked;
  std::vector<haven::monitor::TestRecord> records_one, records_blocked;
  const auto take = [](const haven::monitor::Monitor& m, auto& verdicts, auto& records) {
    verdicts.insert(verdicts.end(), m.verdicts().begin(), m.verdicts().end());
    records.insert(records.end(), m.test_records().begin(), m.test_records().end());
  };
  for (int step = 0; step < kSteps; ++step) {
    monitor->step(std::span(rows).subspan(step * width, width));
    take(*monitor, one_by_one, records_one);
  }
  monitor->finish();
  take(*monitor, one_by_one, records_one);
  for (std::size_t first = 0, n = 1 + size % 5; first < kSteps; first += n, n = n * 3 % 67 + 1) {
    n = std::min<std::size_t>(n, kSteps - first);
    batch->step_block(std::span(rows).subspan(first * width, n * width), n);
    take(*batch, blocked, records_blocked);
  }
  batch->finish();
  take(*batch, blocked, records_blocked);
  if (one_by_one.size() != blocked.size() || records_one.size() != records_blocked.size())
    __builtin_trap();
  for (std::size_t i = 0; i < blocked.size(); ++i) {
    const auto &a = one_by_one[i], &b = blocked[i];
    if (a.formula != b.formula || a.step != b.step || a.truth != b.truth || a.decided != b.decided)
      __builtin_trap();
  }
  for (std::size_t i = 0; i < records_blocked.size(); ++i) {
    const auto &a = records_one[i], &b = records_blocked[i];
    if (a.step != b.step || a.decided != b.decided || a.results != b.results) __builtin_trap();
  }
  return 0;
}
