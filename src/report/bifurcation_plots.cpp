#include "rubid/report/bifurcation_plots.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "branch_figure.h"
#include "gnuplot_run.h"
#include "rubid/bifurcation/continuation.h"
#include "rubid/util/format.h"
#include "sweep_groups.h"

namespace rubid {
namespace {

using report_internal::Group;
using report_internal::MeasuredPkPk;
using report_internal::Q;
using report_internal::ScriptBuilder;

const LawSummary* FindLaw(const FitSummary& r, const std::string& name) {
  for (const LawSummary& l : r.laws)
    if (l.law == name) return &l;
  return nullptr;
}

// The group's model: its store's rig where the file gives it, the law's parameters, its clearance.
bool GroupModel(const LawSummary& law, const Group& g, Model* model, std::string* error) {
  if (!ModelOfLaw(law, model, error)) return false;
  const SweepSummary& s = *g.sweeps.front();
  if (!law.Find("m") && s.rig_m_kg) model->m = *s.rig_m_kg;
  if (!law.Find("k") && s.rig_k_N_per_m) model->k = *s.rig_k_N_per_m;
  if (g.clearance_m > 0) model->d = g.clearance_m;
  return model->IsValid(error);
}

// The group's speed range, widened to whole 10 rpm.
void SpeedRange(const Group& g, double* lo, double* hi) {
  *lo = HUGE_VAL;
  *hi = -HUGE_VAL;
  for (const SweepSummary* s : g.sweeps) {
    *lo = std::min(*lo, s->speed_min_rpm);
    *hi = std::max(*hi, s->speed_max_rpm);
  }
  *lo = 10 * std::floor(*lo / 10);
  *hi = 10 * std::ceil(*hi / 10);
}

// "folds at 1648.4 and 2728.9 rpm; period doublings at 1148.3 (branches 1 and 2) and 1553.1 rpm",
// for the caption: each point once, the branches named where more than one marks it.
std::string BifurcationList(const BranchSet& set) {
  static const char* const kOne[] = {"", "fold", "period doubling", "Neimark–Sacker point", ""};
  const std::vector<DistinctBifurcation> all =
      DistinctBifurcations(set, false, report_internal::MarkTolerance(set, false), 0.5e-6);
  std::string out;
  for (BifurcationKind k : {BifurcationKind::kFold, BifurcationKind::kPeriodDoubling,
                            BifurcationKind::kNeimarkSacker}) {
    std::vector<std::string> at;
    for (const DistinctBifurcation& d : all) {
      if (d.kind != k) continue;
      std::string item = FormatFixed(d.coord, 1);
      // Two distinct points that print the same speed (on two branches apart in pk-pk) say whose.
      int same_speed = 0;
      for (const DistinctBifurcation& e : all)
        same_speed += e.kind == k && FormatFixed(e.coord, 1) == item;
      if (d.branches.size() == 1 && same_speed > 1) {
        item += " (branch " + std::to_string(d.branches.front()) + ")";
      } else if (d.branches.size() > 1) {
        item += " (branches ";
        for (size_t i = 0; i < d.branches.size(); ++i)
          item += (i ? (i + 1 == d.branches.size() ? " and " : ", ") : "") + std::to_string(d.branches[i]);
        item += ")";
      }
      at.push_back(item);
    }
    if (at.empty()) continue;
    std::string list;
    for (size_t i = 0; i < at.size(); ++i)
      list += (i ? (i + 1 == at.size() ? " and " : ", ") : "") + at[i];
    out += (out.empty() ? "" : "; ") + std::string(kOne[static_cast<int>(k)]) +
           (at.size() > 1 ? "s" : "") + " at " + list + " rpm";
  }
  return out.empty() ? "no bifurcation in the range" : out;
}

std::vector<MeasuredPkPk> MeasuredOf(const Group& g) {
  std::vector<MeasuredPkPk> out;
  for (const SweepSummary* s : g.sweeps) {
    const SpeedCurve& m = s->measured;
    if (m.speed_rpm.empty()) continue;
    out.push_back({s->name + " measured", s->direction == "down", m.speed_rpm, m.pp_x_um, m.pp_y_um});
  }
  return out;
}

// A panel pair that says why there is no diagram.
void NoteFigure(const std::string& note, const std::string& file, ScriptBuilder* b) {
  const PlotOptions& o = b->options();
  b->Terminal(o.speed_width_px, o.speed_height_px, file);
  b->s() << "set xrange [0:1]\nset yrange [0:1]\nset label 9 " << Q(note)
         << " at graph 0.5, graph 0.5 center\nplot NaN notitle\nunset label 9\nset autoscale\n"
         << "set output\n";
}

}  // namespace

bool ModelOfLaw(const LawSummary& law, Model* model, std::string* error) {
  *model = Model{};
  if (!ParseLaw(law.law, &model->law)) {
    if (error) *error = "unknown contact law '" + law.law + "'";
    return false;
  }
  for (const ReportedParameter& p : law.parameters) {
    if (double* v = FindParameter(*model, p.name)) *v = p.value;
  }
  return model->IsValid(error);
}

bool AddBifurcationPlots(const FitSummary& result, const Ranking& ranking,
                         const PlotOptions& options, std::vector<PlotFile>* plots,
                         std::string* error) {
  if (!options.bifurcation || ranking.best.empty()) return true;
  const LawSummary* law = FindLaw(result, ranking.best);
  const std::vector<Group> groups = report_internal::GroupSweeps(result);
  if (!law || groups.empty()) return true;
  report_internal::GnuplotJob job;
  if (!job.Start(options, error)) return false;
  ScriptBuilder b(job.tmp.path(), options);
  b.s() << "set encoding utf8\n";
  std::vector<PlotFile> figures;
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    const Group& g = groups[gi];
    const std::vector<MeasuredPkPk> measured = MeasuredOf(g);
    if (measured.empty()) continue;  // as the other figures: a result without curves draws none
    PlotFile f{PlotKind::kBifurcation, "bifurcation-" + std::to_string(gi + 1) + ".svg",
               "Bifurcation diagram of the " + law->law + " fit, " + report_internal::GroupTitle(g),
               "", ""};
    Model model;
    std::string why;
    double lo = 0, hi = 0;
    SpeedRange(g, &lo, &hi);
    BranchSet set;
    if (!GroupModel(*law, g, &model, &why)) {
      set.message = why;
    } else if (!(hi > lo + 1)) {
      set.message = "the sweeps span no speed range";
    } else {
      set = TraceBranches(model, lo, hi, ContinuationOptions{});
    }
    if (!set.ok || set.branches.empty()) {
      const std::string note = "no branch traced: " + (set.message.empty() ? "none found" : set.message);
      f.caption = "The " + law->law + " law at its fitted parameters: " + note + ".";
      NoteFigure(note, f.name, &b);
    } else {
      f.caption = "Periodic orbits of the " + law->law + " law at its fitted parameters over " +
                  FormatFixed(lo, 0) + "–" + FormatFixed(hi, 0) + " rpm (rubid branch): stable " +
                  "solid, unstable dashed, one colour per period; " + BifurcationList(set) +
                  ". Faint grey markers under the branches: the measured pk-pk (filled up, open down) — " +
                  "the branch each sweep rode, and where it jumped.";
      report_internal::BranchFigure(set, "", measured, "", f.name, &b);
    }
    figures.push_back(std::move(f));
  }
  if (figures.empty()) return true;
  if (!b.failed().empty()) {
    if (error) *error = "writing gnuplot data: " + b.failed();
    return false;
  }
  if (!report_internal::RunGnuplot(job.gnuplot, job.tmp.path(), b.s().str(), "the bifurcation diagrams",
                                   &figures, error))
    return false;
  for (PlotFile& f : figures) plots->push_back(std::move(f));
  return true;
}

}  // namespace rubid
