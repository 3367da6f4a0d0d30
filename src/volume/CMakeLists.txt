# Level sets (OpenVDB). Only the .cpp files here and in src/sampling include OpenVDB; Embree is
# confined to winding_vote.cpp.
add_library(scatree_volume STATIC
  distance_sampler.cpp
  level_set.cpp
  level_set_to_mesh.cpp
  mesh_to_volume.cpp
  operations.cpp
  primitives.cpp
  triangle_band.cpp
  vdb_file.cpp
  winding.cpp
  winding_vote.cpp
)
target_link_libraries(scatree_volume PUBLIC scatree_core scatree_io PRIVATE OpenVDB::openvdb TBB::tbb embree)
# The winding number's loops over a batch of points, and the band distance's rows, vectorize only
# when sqrt need not set errno and comparisons may be evaluated unconditionally; neither changes a
# value. (-Wno-psabi: the band's rows are AVX-sized vectors passed between inlined functions, never
# across a library boundary.)
set_source_files_properties(winding.cpp triangle_band.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-Wno-psabi")
