#pragma once
// The 2-D curation operation's reports, shared by `ultramesh-cli curate`, `reconstruct --curate`
// and the app.
#include <string>

#include "algo/curation.h"

namespace um::ops {

/// curation.json: delta, counts, the gap measured after, the time, every change (section,
/// object, source lines, areas before and after, neighbours, what) and every warning.
std::string curation_json(const CurationResult& r, double delta);
/// curation.csv: one row per change, the same fields.
std::string curation_csv(const CurationResult& r);
/// One line for the console: pairs found, objects changed, area removed, the gap after.
std::string curation_summary(const CurationResult& r, double delta);

}  // namespace um::ops
