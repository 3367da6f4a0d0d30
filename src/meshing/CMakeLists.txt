# Mesh clean-up, validation, decimation (meshoptimizer; CGAL for the reference), UVs (CGAL), skinning to a posed
# skeleton (deform), and a level set meshed tile by tile (tiled_mesh).
add_library(scatree_meshing STATIC
  cleanup.cpp
  decimate.cpp
  decimate_edge_collapse.cpp
  deform.cpp
  mesh_checks.cpp
  soup_repair.cpp
  tiled_mesh.cpp
)
target_link_libraries(scatree_meshing PUBLIC scatree_io scatree_skeleton scatree_volume PRIVATE scatree_tubes CGAL::CGAL TBB::tbb meshoptimizer::meshoptimizer)
