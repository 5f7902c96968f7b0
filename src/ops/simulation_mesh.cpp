#include "ops/simulation_mesh.h"

#include <nlohmann/json.hpp>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <functional>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <map>
#include <sstream>
#include <thread>
#include <tuple>

#include "algo/forest_certificate.h"
#include "core/errors.h"
#include "io/text_scan.h"
#include "ops/mesh_ops.h"

extern char** environ;

namespace um::ops {

namespace fs = std::filesystem;

bool EcsRun::ok() const {
  if (!ecs_certificate.ok()) return false;
  for (const auto& c : clipped_certificates)
    if (!c.ok()) return false;
  return result.volume_mismatch() <= 1e-3;
}

EcsBox parse_ecs_box(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string token;
  while (std::getline(ss, token, ',')) {
    try {
      std::size_t used = 0;
      v.push_back(std::stod(token, &used));
      if (token.find_first_not_of(" \t", used) != std::string::npos) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      throw InvalidInput("", 0, "the box must be six numbers X0,Y0,Z0,X1,Y1,Z1; '" + token + "' is not a number",
                         "e.g. 0.5,0.5,0.5,2.5,2.5,2");
    }
  }
  if (v.size() != 6)
    throw InvalidInput("", 0, "the box must be six numbers X0,Y0,Z0,X1,Y1,Z1, not " + std::to_string(v.size()),
                       "e.g. 0.5,0.5,0.5,2.5,2.5,2");
  return {{v[0], v[1], v[2]}, {v[3], v[4], v[5]}};
}

std::string ecs_box_text(const EcsBox& box) {
  std::ostringstream s;
  s << std::setprecision(17) << box.lo.x << "," << box.lo.y << "," << box.lo.z << "," << box.hi.x << "," << box.hi.y
    << "," << box.hi.z;
  return s.str();
}

EcsBox box_around(const std::vector<NamedMesh>& objects, double margin) {
  Box3 box;
  for (const NamedMesh& o : objects)
    for (const Vec3& p : o.mesh.positions()) box.extend(p);
  if (box.empty()) return {{0, 0, 0}, {1, 1, 1}};
  const double pad = margin * norm(box.hi - box.lo);
  return {{box.lo.x - pad, box.lo.y - pad, box.lo.z - pad}, {box.hi.x + pad, box.hi.y + pad, box.hi.z + pad}};
}

EcsRun ecs_run(const std::vector<NamedMesh>& objects, const EcsBox& box, Progress& progress) {
  EcsRun run;
  std::vector<const SurfaceMesh*> ms;
  for (const auto& o : objects) {
    ms.push_back(&o.mesh);
    run.names.push_back(o.name);
  }
  progress.set_total_weight(3);
  progress.begin_stage("extracellular space", 2);
  Progress inner;
  inner.follow_cancellation_of(&progress);
  run.result = extracellular_space(ms, box, inner);
  progress.begin_stage("certifying", 1);
  run.ecs_certificate = certify_mesh(run.result.ecs, inner);
  for (const auto& c : run.result.clipped) run.clipped_certificates.push_back(certify_mesh(c, inner));
  return run;
}

std::vector<NamedMesh> ecs_meshes(const EcsRun& run) {
  std::vector<NamedMesh> out;
  out.push_back({"ecs", run.result.ecs});
  for (std::size_t i = 0; i < run.result.clipped.size(); ++i)
    out.push_back({run.names[run.result.object_of[i]], run.result.clipped[i]});
  return out;
}

std::string ecs_region_name(const EcsRun& run, int region) {
  if (region >= 0 && region < kEcsFirstWall) return ecs_box_face_names()[region];
  return "wall_" + run.names.at(region - kEcsFirstWall);
}

std::string ecs_json(const EcsRun& run, const std::string& command) {
  nlohmann::ordered_json j;
  j["command"] = command;
  j["ok"] = run.ok();
  j["box_volume"] = run.result.box_volume;
  j["ecs_volume"] = run.result.ecs_volume;
  j["objects_volume"] = run.result.objects_volume;
  j["volume_mismatch"] = run.result.volume_mismatch();
  const MeshCertificate& c = run.ecs_certificate;
  j["ecs"] = {{"ok", c.ok()}, {"triangles", c.triangles}, {"components", c.components}, {"closed", c.closed},
              {"manifold", c.manifold}, {"oriented", c.oriented_outward},
              {"self_intersecting_pairs", c.self_intersecting_pairs}, {"area", c.area}, {"problems", c.problems}};
  std::map<int, std::pair<std::size_t, double>> regions;
  const auto& P = run.result.ecs.positions();
  for (std::size_t t = 0; t < run.result.ecs.num_triangles(); ++t) {
    const auto& tri = run.result.ecs.triangles()[t];
    auto& r = regions[run.result.ecs_region[t]];
    ++r.first;
    r.second += 0.5 * norm(cross(P[tri[1]] - P[tri[0]], P[tri[2]] - P[tri[0]]));
  }
  nlohmann::ordered_json rs = nlohmann::ordered_json::array();
  for (const auto& [id, r] : regions)
    rs.push_back({{"region", id}, {"name", ecs_region_name(run, id)}, {"triangles", r.first}, {"area", r.second}});
  j["regions"] = rs;
  nlohmann::ordered_json objs = nlohmann::ordered_json::array();
  for (std::size_t i = 0; i < run.result.clipped.size(); ++i) {
    const MeshCertificate& oc = run.clipped_certificates[i];
    objs.push_back({{"object", run.names[run.result.object_of[i]]}, {"ok", oc.ok()}, {"triangles", oc.triangles},
                    {"volume", oc.volume}, {"area", oc.area}, {"problems", oc.problems}});
  }
  j["clipped_objects"] = objs;
  std::vector<std::string> outside;
  for (int k : run.result.outside) outside.push_back(run.names[k]);
  j["outside_the_box"] = outside;
  return j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

std::string ecs_summary(const EcsRun& run) {
  std::ostringstream s;
  s << std::setprecision(6);
  const MeshCertificate& c = run.ecs_certificate;
  s << (run.ok() ? "PASS" : "FAIL") << " ecs: " << c.triangles << " triangles, " << c.components << " components, "
    << (c.ok() ? "certified" : "NOT certified") << "; box volume " << run.result.box_volume << " = ecs "
    << run.result.ecs_volume << " + objects " << run.result.objects_volume << " (mismatch "
    << run.result.volume_mismatch() << ")\n";
  for (const auto& p : c.problems) s << "  problem: " << p << "\n";
  std::size_t bad = 0;
  for (std::size_t i = 0; i < run.clipped_certificates.size(); ++i)
    if (!run.clipped_certificates[i].ok()) {
      ++bad;
      s << "  clipped object " << run.names[run.result.object_of[i]] << " not certified: "
        << (run.clipped_certificates[i].problems.empty() ? "" : run.clipped_certificates[i].problems.front()) << "\n";
    }
  s << run.result.clipped.size() << " objects clipped at the box (" << bad << " not certified), "
    << run.result.outside.size() << " outside it\n";
  return s.str();
}

void write_ecs(const EcsRun& run, const fs::path& path, const std::string& command) {
  write_mesh_file(ecs_meshes(run), path);
  io::write_file(report_path_for(path, "ecs"), ecs_json(run, command));
  PlyFaceLabels labels{"region", run.result.ecs_region};
  write_ply({"ecs", run.result.ecs}, path.parent_path() / (path.stem().string() + ".ecs_regions.ply"), &labels);
}

namespace {

int wall_marker(int object) { return 10 + 2 * (object + 1); }
int cut_marker(int object) { return 11 + 2 * (object + 1); }

/// The piecewise linear complex tetgen gets: vertices shared by exact position, each triangle
/// once with its marker (the first surface that names it wins: the ECS before the objects).
struct Plc {
  std::vector<Vec3> nodes;
  std::vector<std::array<std::uint32_t, 3>> facets;
  std::vector<int> markers;
  std::map<std::tuple<double, double, double>, std::uint32_t> index;
  std::map<std::array<std::uint32_t, 3>, std::size_t> seen;
  void add(const SurfaceMesh& m, const std::function<int(std::size_t)>& marker) {
    const auto& P = m.positions();
    std::vector<std::uint32_t> g(P.size());
    for (std::size_t i = 0; i < P.size(); ++i) {
      const auto key = std::make_tuple(P[i].x, P[i].y, P[i].z);
      auto it = index.find(key);
      if (it == index.end()) {
        it = index.emplace(key, static_cast<std::uint32_t>(nodes.size())).first;
        nodes.push_back(P[i]);
      }
      g[i] = it->second;
    }
    for (std::size_t t = 0; t < m.num_triangles(); ++t) {
      const auto& tri = m.triangles()[t];
      std::array<std::uint32_t, 3> f{g[tri[0]], g[tri[1]], g[tri[2]]};
      std::array<std::uint32_t, 3> key = f;
      std::sort(key.begin(), key.end());
      if (seen.count(key)) continue;
      seen[key] = facets.size();
      facets.push_back(f);
      markers.push_back(marker(t));
    }
  }
};

std::string number(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

/// Runs argv in `dir` with output to `log`; polls so that Cancel kills it. Returns the exit status.
int run_process(const std::vector<std::string>& argv, const fs::path& dir, const fs::path& log, Progress& progress) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  std::vector<char*> args;
  std::vector<std::string> copy = argv;
  for (auto& a : copy) args.push_back(a.data());
  args.push_back(nullptr);
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);  // posix_spawn_file_actions_addchdir_np is not in every glibc
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  fs::current_path(cwd);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw IoError("cannot run '" + argv[0] + "' (" + std::strerror(rc) +
                  "): install Debian's tetgen package (apt-get install tetgen; scripts/setup-debian.sh does)");
  int status = 0;
  for (;;) {
    const pid_t r = waitpid(pid, &status, WNOHANG);
    if (r == pid) break;
    if (progress.cancelled()) {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      throw Cancelled();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

/// Reads the numbers of a tetgen output file, skipping comments.
std::vector<std::vector<double>> read_table(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw IoError(path.string() + ": tetgen wrote no such file");
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream ls(line);
    std::vector<double> row;
    double v;
    while (ls >> v) row.push_back(v);
    if (!row.empty()) rows.push_back(std::move(row));
  }
  return rows;
}

double tet_volume(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return std::abs(dot(b - a, cross(c - a, d - a))) / 6.0;
}

void write_vtu(const TetMesh& m, const fs::path& path) {
  std::ostringstream s;
  s << std::setprecision(17);
  const std::size_t cells = m.tets.size() + m.faces.size();
  s << "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
    << "<UnstructuredGrid>\n<Piece NumberOfPoints=\"" << m.nodes.size() << "\" NumberOfCells=\"" << cells << "\">\n"
    << "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n";
  for (const Vec3& p : m.nodes) s << p.x << " " << p.y << " " << p.z << "\n";
  s << "</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n";
  for (const auto& t : m.tets) s << t[0] << " " << t[1] << " " << t[2] << " " << t[3] << "\n";
  for (const auto& f : m.faces) s << f[0] << " " << f[1] << " " << f[2] << "\n";
  s << "</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n";
  std::size_t off = 0;
  for (std::size_t i = 0; i < m.tets.size(); ++i) s << (off += 4) << "\n";
  for (std::size_t i = 0; i < m.faces.size(); ++i) s << (off += 3) << "\n";
  s << "</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < m.tets.size(); ++i) s << "10\n";
  for (std::size_t i = 0; i < m.faces.size(); ++i) s << "5\n";
  s << "</DataArray>\n</Cells>\n<CellData Scalars=\"region\">\n"
    << "<DataArray type=\"Int32\" Name=\"region\" format=\"ascii\">\n";
  for (int r : m.tet_region) s << r << "\n";
  for (std::size_t i = 0; i < m.faces.size(); ++i) s << "0\n";
  s << "</DataArray>\n<DataArray type=\"Int32\" Name=\"boundary_marker\" format=\"ascii\">\n";
  for (std::size_t i = 0; i < m.tets.size(); ++i) s << "0\n";
  for (int b : m.face_marker) s << b << "\n";
  s << "</DataArray>\n</CellData>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n";
  io::write_file(path, s.str());
}

void require_certified(const std::string& what, const MeshCertificate& c) {
  if (c.ok()) return;
  throw InvalidInput("", 0,
                     "tetgen would reject " + what + ": " + (c.problems.empty() ? "not certified" : c.problems.front()),
                     "repair it first (ultramesh-cli repair), or improve the forest with --delta");
}

}  // namespace

TetMesh tetrahedralize(const std::vector<NamedMesh>& objects, const EcsRun* ecs, const TetOptions& options,
                       const fs::path& outdir, const std::string& command, Progress& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  TetMesh out;
  progress.set_total_weight(10);
  progress.begin_stage("checking the surfaces", 1);
  Progress inner;
  inner.follow_cancellation_of(&progress);
  Plc plc;
  if (ecs) {
    require_certified("the extracellular space", ecs->ecs_certificate);
    for (std::size_t i = 0; i < ecs->result.clipped.size(); ++i)
      require_certified("object '" + ecs->names[ecs->result.object_of[i]] + "' clipped at the box",
                        ecs->clipped_certificates[i]);
    const auto& reg = ecs->result.ecs_region;
    plc.add(ecs->result.ecs, [&](std::size_t t) { return reg[t] < kEcsFirstWall ? reg[t] + 1 : wall_marker(reg[t] - kEcsFirstWall); });
    for (std::size_t i = 0; i < ecs->result.clipped.size(); ++i) {
      const int k = ecs->result.object_of[i];
      const auto& cr = ecs->result.clipped_region[i];
      plc.add(ecs->result.clipped[i], [&](std::size_t t) { return cr[t] == 0 ? wall_marker(k) : cut_marker(k); });
    }
    for (int f = 0; f < 6; ++f) out.markers.push_back({f + 1, ecs_box_face_names()[f]});
    out.regions.push_back({"ecs", 1, points_inside_each_piece(ecs->result.ecs), 0, 0, ecs->result.ecs_volume});
    for (std::size_t i = 0; i < ecs->result.clipped.size(); ++i) {
      const int k = ecs->result.object_of[i];
      out.regions.push_back({ecs->names[k], 2 + k, points_inside_each_piece(ecs->result.clipped[i]), 0, 0,
                             ecs->result.clipped[i].signed_volume()});
      out.markers.push_back({wall_marker(k), "wall_" + ecs->names[k]});
      out.markers.push_back({cut_marker(k), "cut_" + ecs->names[k]});
    }
  } else {
    std::vector<const SurfaceMesh*> ms;
    for (std::size_t k = 0; k < objects.size(); ++k) {
      require_certified("object '" + objects[k].name + "'", certify_mesh(objects[k].mesh, inner));
      ms.push_back(&objects[k].mesh);
    }
    const ForestCertificate fc = certify_forest(ms, 0, inner);
    if (!fc.ok())
      throw InvalidInput("", 0,
                         "tetgen would reject the objects: " + std::to_string(fc.intersecting_object_pairs) +
                             " pair(s) of objects intersect (first: '" + objects[fc.failing.front().a].name + "' and '" +
                             objects[fc.failing.front().b].name + "')",
                         "reconstruct them as a forest (reconstruct --curate --separate --delta D) or improve with --delta");
    for (std::size_t k = 0; k < objects.size(); ++k) {
      plc.add(objects[k].mesh, [&](std::size_t) { return wall_marker(static_cast<int>(k)); });
      out.regions.push_back({objects[k].name, 2 + static_cast<int>(k), points_inside_each_piece(objects[k].mesh), 0, 0,
                             objects[k].mesh.signed_volume()});
      out.markers.push_back({wall_marker(static_cast<int>(k)), "surface_" + objects[k].name});
    }
  }

  progress.begin_stage("writing the tetgen input", 1);
  fs::create_directories(outdir);
  {
    std::ostringstream s;
    s << "# Ultramesh PLC: " << command << "\n# part 1: nodes\n" << plc.nodes.size() << " 3 0 0\n";
    for (std::size_t i = 0; i < plc.nodes.size(); ++i)
      s << i + 1 << " " << number(plc.nodes[i].x) << " " << number(plc.nodes[i].y) << " " << number(plc.nodes[i].z) << "\n";
    s << "# part 2: facets (3 corners, boundary marker)\n" << plc.facets.size() << " 1\n";
    for (std::size_t i = 0; i < plc.facets.size(); ++i)
      s << "3 " << plc.facets[i][0] + 1 << " " << plc.facets[i][1] + 1 << " " << plc.facets[i][2] + 1 << " "
        << plc.markers[i] << "\n";
    s << "# part 3: holes\n0\n# part 4: regions (seed point, attribute, no volume bound of its own)\n"
      << [&] {
           std::size_t n = 0;
           for (const auto& r : out.regions) n += r.seeds.size();
           return n;
         }()
      << "\n";
    std::size_t line = 0;
    for (const auto& r : out.regions)
      for (const Vec3& q : r.seeds)
        s << ++line << " " << number(q.x) << " " << number(q.y) << " " << number(q.z) << " " << r.attribute << " -1\n";
    io::write_file(outdir / "mesh.smesh", s.str());
  }

  progress.begin_stage("tetgen", 6);
  std::string flags = options.radius_edge > 0 ? "-pq" + number(options.radius_edge) + "A" : std::string("-pA");
  if (options.max_volume > 0) flags += "a" + number(options.max_volume);
  // -M: our triangles are the facets; letting tetgen merge coplanar neighbours into polygons
  // and re-triangulate them crashed it on real neurites with slivers (excel D02).
  flags += "MQ";
  out.tetgen_command = options.tetgen + " " + flags + " mesh.smesh";
  for (const char* ext : {"node", "ele", "face", "edge"}) fs::remove(outdir / (std::string("mesh.1.") + ext));
  const int status = run_process({options.tetgen, flags, "mesh.smesh"}, outdir, outdir / "tetgen.log", progress);
  if (status != 0) {
    std::string log = fs::exists(outdir / "tetgen.log") ? io::read_file(outdir / "tetgen.log") : "";
    if (log.size() > 800) log = log.substr(log.size() - 800);
    throw InvalidInput((outdir / "mesh.smesh").string(), 0,
                       "tetgen failed (exit status " + std::to_string(status) + "): " + log,
                       "see " + (outdir / "tetgen.log").string());
  }

  progress.begin_stage("reading the tetrahedra", 2);
  for (const char* ext : {"node", "ele", "face"})
    fs::rename(outdir / (std::string("mesh.1.") + ext), outdir / (std::string("mesh.") + ext));
  fs::remove(outdir / "mesh.1.edge");
  const auto nodes = read_table(outdir / "mesh.node");
  const auto eles = read_table(outdir / "mesh.ele");
  const auto faces = read_table(outdir / "mesh.face");
  if (nodes.empty() || eles.empty()) throw IoError((outdir / "mesh.ele").string() + ": tetgen wrote no tetrahedra");
  const int base = static_cast<int>(nodes[1][0]);  // 1: indices as in our input
  for (std::size_t i = 1; i < nodes.size(); ++i) out.nodes.push_back({nodes[i][1], nodes[i][2], nodes[i][3]});
  std::map<int, std::size_t> region_index;
  for (std::size_t i = 0; i < out.regions.size(); ++i) region_index[out.regions[i].attribute] = i;
  // tetgen numbers the enclosed volumes no seed reached (a pocket of space between an object
  // and the box, say) with new attributes: each goes to the surface around it, tested at the
  // centroid of one of its tetrahedra, else to the ECS.
  std::vector<const SurfaceMesh*> region_surfaces;
  if (ecs) {
    region_surfaces.push_back(nullptr);
    for (const auto& c : ecs->result.clipped) region_surfaces.push_back(&c);
  } else {
    for (const auto& o : objects) region_surfaces.push_back(&o.mesh);
  }
  std::map<int, int> renamed;
  bool rewrote = false;
  for (std::size_t i = 1; i < eles.size(); ++i) {
    const auto& r = eles[i];
    std::array<std::uint32_t, 4> t;
    for (int k = 0; k < 4; ++k) t[k] = static_cast<std::uint32_t>(r[1 + k] - base);
    int attr = r.size() > 5 ? static_cast<int>(r[5]) : 0;
    if (!region_index.count(attr)) {
      auto it = renamed.find(attr);
      if (it == renamed.end()) {
        const Vec3 c = 0.25 * (out.nodes[t[0]] + out.nodes[t[1]] + out.nodes[t[2]] + out.nodes[t[3]]);
        int to = ecs ? 1 : 0;
        for (std::size_t k = 0; k < region_surfaces.size(); ++k) {
          if (!region_surfaces[k]) continue;
          const Box3 b = region_surfaces[k]->bounding_box();  // spares building a tree per surface
          if (c.x < b.lo.x || c.y < b.lo.y || c.z < b.lo.z || c.x > b.hi.x || c.y > b.hi.y || c.z > b.hi.z) continue;
          if (contains_point(*region_surfaces[k], c)) to = out.regions[k].attribute;
        }
        it = renamed.emplace(attr, to).first;
      }
      attr = it->second;
      rewrote = true;
    }
    out.tets.push_back(t);
    out.tet_region.push_back(attr);
    auto it = region_index.find(attr);
    if (it != region_index.end()) {
      ++out.regions[it->second].tetrahedra;
      out.regions[it->second].volume += tet_volume(out.nodes[t[0]], out.nodes[t[1]], out.nodes[t[2]], out.nodes[t[3]]);
    }
  }
  if (rewrote) {  // mesh.ele with the attributes of report.json
    std::ostringstream s;
    s << out.tets.size() << "  4  1\n";
    for (std::size_t i = 0; i < out.tets.size(); ++i)
      s << i + base << "  " << out.tets[i][0] + base << " " << out.tets[i][1] + base << " " << out.tets[i][2] + base << " "
        << out.tets[i][3] + base << "  " << out.tet_region[i] << "\n";
    s << "# Generated by tetgen (" << out.tetgen_command << "); attributes of unseeded volumes set by Ultramesh\n";
    io::write_file(outdir / "mesh.ele", s.str());
  }
  out.unseeded_volumes = renamed.size();
  for (std::size_t i = 1; i < faces.size(); ++i) {
    const auto& r = faces[i];
    out.faces.push_back({static_cast<std::uint32_t>(r[1] - base), static_cast<std::uint32_t>(r[2] - base),
                         static_cast<std::uint32_t>(r[3] - base)});
    out.face_marker.push_back(r.size() > 4 ? static_cast<int>(r[4]) : 0);
  }
  write_vtu(out, outdir / "mesh.vtu");
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::ordered_json j;
  j["command"] = command;
  j["tetgen"] = out.tetgen_command;
  j["nodes"] = out.nodes.size();
  j["tetrahedra"] = out.tets.size();
  j["boundary_faces"] = out.faces.size();
  j["unseeded_volumes_assigned"] = out.unseeded_volumes;
  j["seconds"] = out.seconds;
  nlohmann::ordered_json regions = nlohmann::ordered_json::array();
  for (const auto& r : out.regions)
    regions.push_back({{"name", r.name}, {"attribute", r.attribute}, {"tetrahedra", r.tetrahedra},
                       {"volume", r.volume}, {"surface_volume", r.surface_volume}});
  j["regions"] = regions;
  std::map<int, std::size_t> per_marker;
  for (int m : out.face_marker) ++per_marker[m];
  nlohmann::ordered_json markers = nlohmann::ordered_json::array();
  for (const auto& [id, name] : out.markers)
    markers.push_back({{"marker", id}, {"name", name}, {"faces", per_marker.count(id) ? per_marker[id] : 0}});
  j["boundary_markers"] = markers;
  io::write_file(outdir / "report.json", j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace));
  return out;
}

std::string tetmesh_summary(const TetMesh& m) {
  std::ostringstream s;
  s << std::setprecision(6) << m.nodes.size() << " nodes, " << m.tets.size() << " tetrahedra, " << m.faces.size()
    << " boundary faces (" << m.tetgen_command << ", " << m.seconds << " s)\n";
  for (const auto& r : m.regions)
    s << "  region " << r.attribute << " " << r.name << ": " << r.tetrahedra << " tetrahedra, volume " << r.volume
      << " (surface " << r.surface_volume << ")\n";
  return s.str();
}

}  // namespace um::ops
