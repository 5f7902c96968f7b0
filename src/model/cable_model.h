#pragma once
// A cable model: compartments (NEURON sections) with their equivalent cylinders, the mesh region
// each stands for, and the interfaces between them. Made by algo/cable.h, written by
// io/cable_io.h. Units are the mesh's (lengths, areas units^2, volumes units^3).
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry.h"

namespace um {

/// One compartment: a mesh region and its equivalent cylinder.
struct CableSection {
  int parent = -1;          ///< index of the parent section, -1 for a root
  double parent_x = 1.0;    ///< where on the parent the 0 end attaches, in [0, 1]
  int parent_interface = -1;  ///< the interface shared with the parent, -1 for a root
  double area = 0;          ///< sum of the region's triangle areas
  double volume = 0;        ///< volume of the region closed by its ring fans
  double length = 0;        ///< equivalent cylinder length A^2 / (4 pi V)
  double diameter = 0;      ///< equivalent cylinder diameter 4 V / A
  double axis_length = 0;   ///< length of `axis`, the skeleton path through the region
  std::vector<Vec3> axis;   ///< 0-end ring centroid, skeleton points, 1-end ring centroid
  std::size_t triangles = 0;
  std::vector<int> interfaces;  ///< every interface of the region (tree and cut)
};

/// The mesh edges between two regions.
struct CableInterface {
  int a = -1, b = -1;       ///< the two sections, a < b
  std::size_t edges = 0;
  double perimeter = 0;
  Vec3 centroid{};          ///< length-weighted centroid of the ring: the apex of both fans
  bool cut = false;         ///< left out of the tree to break a cycle
};

struct CableModel {
  std::vector<CableSection> sections;        ///< parents come before their children
  std::vector<CableInterface> interfaces;
  std::vector<std::int32_t> triangle_section;  ///< per mesh triangle
  double mesh_area = 0, mesh_volume = 0;
  std::size_t skeleton_vertices = 0, skeleton_edges = 0;
  std::size_t contraction_iterations = 0;
  std::size_t initial_regions = 0, merged_illegal = 0, merged_short = 0;
  std::size_t cavities_merged = 0;  ///< inner walls (components of negative volume) joined to a section
  std::size_t planes_cut = 0;   ///< interfaces moved to their least-squares plane
  std::size_t planes_kept = 0;  ///< interfaces left as they were (the plane's loop was not usable)
  std::size_t cycles_cut = 0, components = 0;
  int genus = 0;  ///< of the mesh (Euler characteristic per component)
  /// Handles not seen as cycles of sections: genus minus cycles cut, each inside one region
  /// (a section whose region is not a tube); reported in the warnings.
  std::size_t handles_inside_sections = 0;
  /// From the input check (CableOptions::check_self_intersections); -1 when not checked.
  long input_self_intersecting_pairs = -1, input_degenerate_triangles = -1;
  double seconds_contraction = 0, seconds_regions = 0, seconds_fitting = 0;
  std::vector<std::string> warnings;

  /// For each section, the root section of its tree (parents come before their children).
  std::vector<int> section_roots() const {
    std::vector<int> root(sections.size());
    for (std::size_t i = 0; i < sections.size(); ++i)
      root[i] = sections[i].parent < 0 ? static_cast<int>(i) : root[static_cast<std::size_t>(sections[i].parent)];
    return root;
  }
  /// Sum of pi d L over the sections (NEURON's area() summed).
  double cable_area() const {
    double a = 0;
    for (const auto& s : sections) a += kPi * s.diameter * s.length;
    return a;
  }
  /// Sum of pi d^2 L / 4 over the sections.
  double cable_volume() const {
    double v = 0;
    for (const auto& s : sections) v += 0.25 * kPi * s.diameter * s.diameter * s.length;
    return v;
  }
  static constexpr double kPi = 3.14159265358979323846;
};

}  // namespace um
