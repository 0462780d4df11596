// The double instantiation of the Taylor-series flow (taylor_flow.h); Jet instantiations come
// from the fit's translation units, which include the header.
#include "rubid/simulate/taylor_flow.h"

namespace rubid {

template class TaylorFlow<double>;

}  // namespace rubid
