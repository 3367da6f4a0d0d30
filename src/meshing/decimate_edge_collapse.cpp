// The translation unit that includes CGAL's surface mesh simplification: the reference decimation.
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Count_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/LindstromTurk_placement.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include "core/error.h"
#include "core/log.h"
#include "meshing/decimate.h"

namespace scatree::meshing {
namespace {

using Kernel = CGAL::Simple_cartesian<double>;
using Surface = CGAL::Surface_mesh<Kernel::Point_3>;
namespace SMS = CGAL::Surface_mesh_simplification;

// Reports collapses done against collapses needed; CGAL runs for many seconds on a large tree.
struct ProgressVisitor : SMS::Edge_collapse_visitor_base<Surface> {
  Progress* progress;
  std::uint64_t* collapsed;
  void OnCollapsed(const Profile&, const Surface::Vertex_index&) { progress->update(++*collapsed); }
};

}  // namespace

io::Mesh decimate_edge_collapse(const io::Mesh& mesh, std::size_t max_faces) {
  if (mesh.triangles.size() <= max_faces) {
    io::Mesh copy = mesh;
    copy.normals.clear();
    return copy;
  }
  Surface surface;
  std::vector<Surface::Vertex_index> vertex(mesh.positions.size());
  for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
    vertex[i] = surface.add_vertex(Kernel::Point_3(mesh.positions[i].x, mesh.positions[i].y, mesh.positions[i].z));
  }
  for (std::size_t f = 0; f < mesh.triangles.size(); ++f) {
    const auto& t = mesh.triangles[f];
    if (surface.add_face(vertex[t[0]], vertex[t[1]], vertex[t[2]]) == Surface::null_face()) {
      throw RuntimeError("cannot decimate: face " + std::to_string(f) + " makes the mesh non-manifold");
    }
  }
  // A closed triangle mesh has three edges for every two faces; each collapse removes two faces.
  SMS::Count_stop_predicate<Surface> stop(max_faces * 3 / 2);
  Progress progress("decimate (CGAL edge collapse)", (mesh.triangles.size() - max_faces) / 2);
  std::uint64_t collapsed = 0;
  ProgressVisitor visitor;
  visitor.progress = &progress;
  visitor.collapsed = &collapsed;
  // Lindstrom-Turk cost and placement, CGAL's default (Garland-Heckbert would need Eigen), with
  // collapses refused where a face would flip: on thin twigs the bare placement can throw a
  // vertex far off the surface.
  SMS::Bounded_normal_change_placement<SMS::LindstromTurk_placement<Surface>> placement;
  SMS::edge_collapse(surface, stop,
                     CGAL::parameters::get_cost(SMS::LindstromTurk_cost<Surface>()).get_placement(placement).visitor(visitor));
  surface.collect_garbage();
  progress.finish(std::to_string(surface.number_of_faces()) + " faces");

  io::Mesh out;
  out.positions.reserve(surface.number_of_vertices());
  for (Surface::Vertex_index v : surface.vertices()) {
    const auto& p = surface.point(v);
    out.positions.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()));
  }
  out.triangles.reserve(surface.number_of_faces());
  for (Surface::Face_index f : surface.faces()) {
    io::Triangle t{};
    int k = 0;
    for (Surface::Vertex_index v : CGAL::vertices_around_face(surface.halfedge(f), surface)) t[k++] = static_cast<std::uint32_t>(v.idx());
    out.triangles.push_back(t);
  }
  return out;
}

}  // namespace scatree::meshing
