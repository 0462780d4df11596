// Cross-check against an independent simulator (SciPy DOP853, rtol 1e-10, events as terminal
// events): tests/data/reference_steady_from_rest.csv, copied from shared/reference/. Each row:
// from rest, 300 revolutions at constant speed, then 50 revolutions sampled 512 times each.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "rubid/features/features.h"
#include "test_support.h"

namespace rubid {
namespace {

struct Row {
  Model model;
  double rpm, pp_x, pp_y, max_y, mean_x, mean_y;  // um for the responses
};

std::vector<Row> ReadReference() {
  std::ifstream in(std::string(RUBID_TEST_DATA) + "/reference_steady_from_rest.csv");
  std::string line;
  std::getline(in, line);
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) f.push_back(cell);
    if (f.size() < 13) continue;
    Row r;
    EXPECT_TRUE(ParseLaw(f[0], &r.model.law));
    r.model.d = std::stod(f[1]);
    if (!f[2].empty()) r.model.Kc = std::stod(f[2]);
    r.model.mu = std::stod(f[3]);
    if (!f[4].empty()) r.model.nu = std::stod(f[4]);
    r.model.e = std::stod(f[5]);
    r.model.db = std::stod(f[6]);
    r.rpm = std::stod(f[7]);
    r.pp_x = std::stod(f[8]);
    r.pp_y = std::stod(f[9]);
    r.max_y = std::stod(f[10]);
    r.mean_x = std::stod(f[11]);
    r.mean_y = std::stod(f[12]);
    rows.push_back(r);
  }
  return rows;
}

// pk-pk agrees to 3e-5 relative (the reference's 512-sample pk-pk is good to ~1e-5). The orbit
// centre agrees to 0.05 um: the reference's means carry a bias of about A/25600 (it includes
// both ends of its 50-revolution window). The one non-periodic row (d = 0.1 mm, 1500 rpm: the
// keyphasor dots wander, in both simulators) can only agree as a sample of the same attractor.
TEST(Reference, SteadyFromRestMatchesIndependentSimulator) {
  const auto rows = ReadReference();
  ASSERT_EQ(rows.size(), 20u);
  for (const auto& r : rows) {
    const auto run = test::RunConstant(r.model, r.rpm, State{}, 300, 50, 512);
    ASSERT_TRUE(run.status.ok) << run.status.message;
    SynchronousRecord rec;
    rec.samples_per_rev = 512;
    rec.x = run.x;
    rec.y = run.y;
    rec.rpm.assign(50, r.rpm);
    FeatureOptions fo;
    fo.refine_peaks = false;  // as the reference does
    const Features f = ExtractFeatures(rec, fo);
    const bool periodic = f.period != 0;
    const double rel = periodic ? 3e-5 : 0.03;
    const std::string what = std::string(LawName(r.model.law)) + " d=" +
                             std::to_string(r.model.d) + " db=" + std::to_string(r.model.db) +
                             " " + std::to_string(r.rpm) + " rpm";
    EXPECT_NEAR(f.pp_x * 1e6, r.pp_x, rel * r.pp_x) << what;
    EXPECT_NEAR(f.pp_y * 1e6, r.pp_y, rel * r.pp_y) << what;
    EXPECT_NEAR(*std::max_element(run.y.begin(), run.y.end()) * 1e6, r.max_y, rel * r.max_y)
        << what;
    EXPECT_NEAR(f.mean_x * 1e6, r.mean_x, periodic ? 0.05 : 0.5) << what;
    EXPECT_NEAR(f.mean_y * 1e6, r.mean_y, periodic ? 0.05 : 0.5) << what;
    if (r.model.d == 1e-4 && r.rpm == 1500 && r.model.db == 0 &&
        r.model.law == ContactLaw::kPiecewiseLinear) {
      EXPECT_FALSE(periodic) << what;
    } else {
      EXPECT_TRUE(periodic) << what;
    }
  }
}

}  // namespace
}  // namespace rubid
