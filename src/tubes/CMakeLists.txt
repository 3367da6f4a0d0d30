# Skeleton -> level set: the tapered round-cone voxelizer.
add_library(scatree_tubes STATIC
  bark_uvs.cpp
  tubes.cpp
  voxel_bound.cpp
)
target_link_libraries(scatree_tubes PUBLIC scatree_skeleton scatree_volume PRIVATE OpenVDB::openvdb TBB::tbb)
# sqrt without errno and no FP traps, so the eight-voxel distance loop runs in vector registers; the results are
# the same IEEE square roots.
set_source_files_properties(tubes.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math")
