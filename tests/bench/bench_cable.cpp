// Cable benchmark (issue 6): surface mesh to cable model, stage by stage, against the skeleton a
// C++ user gets from CGAL in one call (extract_mean_curvature_flow_skeleton, default
// parameters: a skeleton only, no segmentation, radii, areas or volumes), in the same run.
//
// usage: bench_cable [MESH...] [--min-aspect A] [--no-medial] [--no-baseline]
// Without MESH: the inputs of dissertation Table 4.1 we have (elk, gargoyle from
// ../shared/data/meshes/watertight), the healed Kinney axon, a 24k-triangle dendrite (calibration
// d30, sections 40-76, reconstructed here) and the whole calibration dendrites d30 and d04.
// Times are wall clock on one thread (one object at a time).
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "algo/cable.h"
#include "io/mesh_io.h"
#include "io/readers.h"
#include "ops/reconstruct.h"

namespace fs = std::filesystem;

namespace {

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

struct Input {
  std::string label;
  um::SurfaceMesh mesh;
};

um::SurfaceMesh reconstructed(const fs::path& series, const std::string& object, int first, int last) {
  um::Progress progress;
  const um::Series s = um::read_any(series, progress);
  um::ops::ReconstructOptions o;
  o.objects_regex = "^" + object + "$";
  if (first >= 0) o.first_section = first, o.last_section = last;
  const auto r = um::ops::reconstruct(s, o, progress);
  return r.objects.empty() ? um::SurfaceMesh{} : r.objects.front().tiled.mesh;
}

}  // namespace

int main(int argc, char** argv) {
  um::CableOptions options;
  bool baseline = true;
  std::vector<Input> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--min-aspect" && i + 1 < argc) options.min_aspect = std::atof(argv[++i]);
    else if (a == "--no-medial") options.medially_centered = false;
    else if (a == "--no-baseline") baseline = false;
    else
      for (auto& nm : um::read_meshes(a)) inputs.push_back({fs::path(a).filename().string() + ":" + nm.name, nm.mesh});
  }
  if (inputs.empty()) {
    const fs::path data = ULTRAMESH_SHARED_DATA;
    for (const char* m : {"meshes/watertight/elk.off", "meshes/watertight/gargoyle.off",
                          "meshes/neuropil_kinney/meshheal/a001_healed.mesh"})
      if (fs::exists(data / m)) inputs.push_back({fs::path(m).filename().string(), um::read_meshes(data / m).front().mesh});
    const fs::path cal = data / "reconstruct/pyrecon_test_series/calibrationTool/calibration.ser";
    if (fs::exists(cal)) {
      inputs.push_back({"calibration d30, sections 40-76", reconstructed(cal, "d30", 40, 76)});
      inputs.push_back({"calibration d30", reconstructed(cal, "d30", -1, -1)});
      inputs.push_back({"calibration d04", reconstructed(cal, "d04", -1, -1)});
    }
  }
  std::printf("%-34s %9s %9s %8s %8s %8s %9s %9s %9s %8s %7s\n", "input", "triangles", "sections", "contract",
              "regions", "fitting", "total_s", "cgal_s", "ratio", "area_err", "cycles");
  for (const Input& in : inputs) {
    um::Progress progress;
    const double t0 = now();
    um::CableModel m;
    try {
      m = um::build_cable_model(in.mesh, options, progress);
    } catch (const um::Error& e) {
      std::printf("%-34s failed: %s\n", in.label.c_str(), e.what());
      continue;
    }
    const double ours = now() - t0;
    double theirs = 0;
    if (baseline) {
      const double t1 = now();
      um::cgal_default_skeleton(in.mesh);
      theirs = now() - t1;
    }
    const double area_err = (m.cable_area() - in.mesh.area()) / in.mesh.area();
    std::printf("%-34s %9zu %9zu %8.3f %8.3f %8.3f %9.3f %9.3f %9.2f %8.1e %7zu\n", in.label.c_str(),
                in.mesh.num_triangles(), m.sections.size(), m.seconds_contraction, m.seconds_regions, m.seconds_fitting,
                ours, theirs, baseline ? ours / theirs : 0.0, area_err, m.cycles_cut);
  }
  return 0;
}
