#pragma once
// Exact 2-D predicates on double coordinates for the code outside src/algo that must not see
// CGAL (CGAL's filtered exact predicates inside predicates.cpp).
#include <vector>

#include "core/geometry.h"

namespace um {

/// +1 when c lies left of the line a->b, -1 right, 0 on it (exact).
int orientation(Vec2 a, Vec2 b, Vec2 c);

/// Whether the closed segment ab and the closed box share a point (exact).
bool segment_meets_box(Vec2 a, Vec2 b, const Box2& box);

/// Whether p lies inside the closed ring (even-odd; on the boundary counts as inside; exact).
bool point_in_ring(Vec2 p, const std::vector<Vec2>& ring);

/// Whether the region enclosed by `ring` (a closed polygon) and the closed box share a point:
/// a vertex in the box, an edge through it, or the box inside the ring (exact).
bool ring_meets_box(const std::vector<Vec2>& ring, const Box2& box);

}  // namespace um
