// The report's bifurcation diagram: the best-ranked law at its fitted parameters, per clearance,
// continued over the measured speed range (bifurcation/continuation.h: every branch a stepped
// sweep lands on and the unstable ones joining them), with the measured up and down pk-pk as
// faint markers under the branches — which branch each sweep rode and where it jumped.
#pragma once

#include <string>
#include <vector>

#include "rubid/model/model.h"
#include "rubid/rank/rank.h"
#include "rubid/report/fit_summary.h"
#include "rubid/report/plots.h"

namespace rubid {

// The model of a fitted law: the defaults, the law, and every parameter the law's entry reports
// (fitted or fixed). False, with a message, when the law is unknown or the model is invalid.
bool ModelOfLaw(const LawSummary& law, Model* model, std::string* error);

// One figure (PlotKind::kBifurcation, "bifurcation-N.svg") per clearance group of the result,
// for ranking.best, appended to plots. Nothing is added (and no error) when nothing is ranked,
// PlotOptions::bifurcation is off or a group has no measured curve; a group whose branches cannot be traced gets a figure that
// says why. Fails only when gnuplot fails.
bool AddBifurcationPlots(const FitSummary& result, const Ranking& ranking,
                         const PlotOptions& options, std::vector<PlotFile>* plots,
                         std::string* error);

}  // namespace rubid
