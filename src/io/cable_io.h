#pragma once
// Writers of cable models: NEURON hoc, SWC, the section table (CSV) and the mesh with a
// per-triangle section label (PLY, through io/mesh_io.h write_ply), so that a NEURON section can be followed to its mesh patch.
//
// Lengths are written in microns: `microns_per_unit` converts the model's units (1 for series in
// microns, 0.001 for meshes in nanometres).
#include <filesystem>
#include <string>
#include <vector>

#include "model/cable_model.h"

namespace um {

/// A hoc identifier for an object name: characters outside [A-Za-z0-9_] become '_', a leading
/// digit or underscore gets the prefix "n", and names NEURON already uses (area, diam, L, v, ...)
/// get the suffix "_sec".
std::string hoc_identifier(const std::string& object_name);

/// One section array NAME[N]: `L`, `diam` and `nseg` (the d_lambda rule at 100 Hz with Ra 35.4
/// ohm cm and cm 1 uF/cm2) per section, and `connect child(0), parent(x)` statements that make
/// each connected piece a tree. The comments give the mesh region of every section.
std::string cable_hoc(const CableModel& model, const std::string& object_name, double microns_per_unit,
                      const std::string& source);

/// The root section of every tree of the model, the tree of largest area first.
std::vector<int> cable_trees(const CableModel& model);

/// SWC of one tree (id, type 3, x, y, z, radius, parent) given by its root section: each
/// section's axis points (the skeleton's true geometry) with one radius per section, chosen so
/// that the frustums NEURON's Import3d builds have the mesh region's area (bounded to 1/4..4
/// times the equivalent cylinder's radius); the volume then differs by the ratio of the region's
/// equivalent length to its axis length. A section's first point hangs from the parent's axis
/// point nearest where it attaches. Column 6 is a radius. One tree per file: Import3d joins
/// every further root of a file to its first point.
std::string cable_swc(const CableModel& model, const std::string& object_name, double microns_per_unit,
                      const std::string& source, int tree_root);

/// The areas and volumes NEURON computes from the frustums of cable_swc over all trees
/// (Import3d keeps every point), in microns: for comparing with the mesh.
struct SwcFigures {
  double area = 0, volume = 0, length = 0;
};
SwcFigures swc_figures(const CableModel& model, double microns_per_unit);

/// section,name,parent,parent_x,L_um,diam_um,area_um2,volume_um3,axis_length_um,triangles,
/// interfaces; then a blank line and the interfaces: interface,section_a,section_b,cut,edges,
/// perimeter_um,cx,cy,cz.
std::string cable_regions_csv(const CableModel& model, const std::string& object_name, double microns_per_unit);


}  // namespace um
