add_library(scatree_io STATIC
  input.cpp
  instance_files.cpp
  instances.cpp
  mesh.cpp
  mesh_files.cpp
  mesh_writers.cpp
  ply_reader.cpp
  point_files.cpp
  points.cpp
  skeleton_files.cpp
  usd_stage.cpp
)
target_link_libraries(scatree_io PUBLIC scatree_core scatree_skeleton PRIVATE CGAL::CGAL TBB::tbb)
