#pragma once
// Internal to um_ops (.cpp files only; it brings nlohmann/json in): pieces of JSON that several
// operations' reports share.
#include <nlohmann/json.hpp>

#include "algo/verify.h"

namespace um::ops::detail {

/// A mesh certificate as the reports write it (ok, counts, closed/manifold/outward, problems).
nlohmann::ordered_json certificate_json(const MeshCertificate& c);

}  // namespace um::ops::detail
