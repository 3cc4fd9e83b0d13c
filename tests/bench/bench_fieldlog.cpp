// The field log's cost: encoding one control period's record (the logger task's work per
// period), writing it through the MCAP writer to a file, and a grid (the largest record).
// The logger's CPU share at 50 Hz is this per-record cost times 50 per second, plus a
// grid at 10 Hz; convoyd's --profile-json shows the logger task's own run time.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>

#include "convoy/fieldlog/field_log.hpp"

namespace {

using namespace convoy::fieldlog;

Period period(int k) {
  Period p;
  p.t = 0.02 * k;
  p.t_real_ns = 1'700'000'000'000'000'000 + k * 20'000'000LL;
  p.period = static_cast<std::uint64_t>(k);
  p.ego_have = true;
  p.odom_px = 0.1 * k;
  p.lead.heard = p.follow.heard = true;
  p.cmd_speed = 5.0;
  p.plan_n = 41;
  return p;
}

Grid grid(int occupied) {
  Grid g;
  g.cells_x = g.cells_y = 200;
  std::mt19937 rng(1);
  std::uniform_int_distribution<std::uint32_t> cell(0, 200 * 200 - 1);
  for (int k = 0; k < occupied; ++k) {
    g.cell.push_back(cell(rng));
    g.count.push_back(3);
  }
  return g;
}

void BM_EncodePeriod(benchmark::State& state) {
  std::vector<std::uint8_t> out;
  out.reserve(4096);
  const Period p = period(1);
  for (auto _ : state) {
    encode(p, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = static_cast<double>(out.size());
}
BENCHMARK(BM_EncodePeriod);

// The same record as JSON (the jsonschema + JSON choice MCAP also offers), each field by
// its name and typed value through the record's own visit(): what CDR was weighed against.
struct JsonWriter {
  nlohmann::json j = nlohmann::json::object();
  std::string prefix;
  template <class T>
  void operator()(const char* name, const T& value, const char* /*unit*/, const char* /*doc*/) {
    j[prefix + name] = value;
  }
  template <class Sub>
  void group(const char* name, Sub& sub) {
    const std::string keep = prefix;
    prefix += std::string(name) + "_";
    sub.visit(*this);
    prefix = keep;
  }
};

void BM_EncodePeriodAsJson(benchmark::State& state) {
  Period p = period(1);
  std::size_t bytes = 0;
  for (auto _ : state) {
    JsonWriter w;
    p.visit(w);
    const std::string text = w.j.dump();
    bytes = text.size();
    benchmark::DoNotOptimize(text.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodePeriodAsJson);

void BM_EncodeGrid(benchmark::State& state) {
  std::vector<std::uint8_t> out;
  const Grid g = grid(static_cast<int>(state.range(0)));
  for (auto _ : state) {
    encode(g, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["bytes"] = static_cast<double>(out.size());
}
BENCHMARK(BM_EncodeGrid)->Arg(500)->Arg(4000);

// Encode and write, handing the buffer to the kernel every 5 records (the logger's 100 ms
// at 50 Hz), to a file in the temporary directory (page cache: no fdatasync).
void BM_WritePeriodToFile(benchmark::State& state) {
  const auto path = std::filesystem::temp_directory_path() / ("bench_fieldlog_" + std::to_string(::getpid()) + ".mcap");
  FieldLogWriter w;
  FieldLogOptions o;
  o.path = path.string();
  o.sync_s = 1e9;
  if (!w.open(o, 0)) {
    state.SkipWithError(w.error().c_str());
    return;
  }
  int k = 0;
  for (auto _ : state) {
    const Period p = period(k);
    w.write(p, static_cast<std::uint64_t>(p.t_real_ns));
    if (++k % 5 == 0) (void)w.tick(k);
  }
  (void)w.close();
  state.SetBytesProcessed(static_cast<std::int64_t>(w.bytes()));
  state.SetItemsProcessed(k);
  std::filesystem::remove(path);
}
BENCHMARK(BM_WritePeriodToFile);

}  // namespace

BENCHMARK_MAIN();
