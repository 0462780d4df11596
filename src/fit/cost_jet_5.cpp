#include "cost_jets.h"

namespace rubid {
template bool EvaluateSweepJets<5>(const SweepTarget&, const std::vector<FreeParameter>&,
                                    const double*, const ForwardOptions&, double*, double*, int*,
                                    std::string*);
}  // namespace rubid
