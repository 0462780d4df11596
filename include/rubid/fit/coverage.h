// Whether a fit's 95 % interval holds a known truth (the calibration studies, docs/uncertainty.md
// "Calibration on DAQ-like records"): the profile-likelihood interval where one was found on
// both sides, otherwise the Wald interval; an angle is compared within a turn of the estimate.
#pragma once

#include "rubid/fit/fit.h"

namespace rubid {

// The 95 % interval of p (SI): the profile's when both its ends were found (returns true), else
// Wald's (false; without a standard error that interval means nothing).
bool ParameterInterval(const LawFit& fit, const ParameterEstimate& p, double* lower, double* upper);

// Whether that interval holds truth (SI). The phase beta is taken within half a turn of the
// estimate first (-180 deg and 180 deg are one angle). Says nothing of identifiability: the
// studies count coverage over the fits that flag the parameter identifiable.
bool IntervalHoldsTruth(const LawFit& fit, const ParameterEstimate& p, double truth);

}  // namespace rubid
