// The report as one self-contained HTML page (--html FILE): the summary
// numbers, the per-second series as line charts and the three histograms
// as bar charts, all inline SVG. Nothing is fetched (no scripts, fonts or
// style sheets from elsewhere), so the page opens offline and can be
// attached to a ticket as it is.
//
// A pure function of the report; thread-safe as such.
#pragma once

#include <string>

#include "load/report.h"

namespace rotsync::load {

std::string to_html(const Report& report);

}  // namespace rotsync::load
