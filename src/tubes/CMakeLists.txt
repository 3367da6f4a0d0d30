# Skeleton -> level set: the tapered round-cone voxelizer.
add_library(scatree_tubes STATIC
  bark_uvs.cpp
  tubes.cpp
)
target_link_libraries(scatree_tubes PUBLIC scatree_skeleton scatree_volume PRIVATE OpenVDB::openvdb TBB::tbb)
