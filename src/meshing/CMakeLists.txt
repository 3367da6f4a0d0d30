# Mesh clean-up, validation, decimation (meshoptimizer; CGAL for the reference), UVs (CGAL).
add_library(scatree_meshing STATIC
  cleanup.cpp
  decimate.cpp
  decimate_edge_collapse.cpp
  mesh_checks.cpp
  soup_repair.cpp
)
target_link_libraries(scatree_meshing PUBLIC scatree_io PRIVATE CGAL::CGAL TBB::tbb meshoptimizer::meshoptimizer)
