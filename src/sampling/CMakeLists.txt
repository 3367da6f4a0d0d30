# Attraction points from level sets.
add_library(scatree_sampling STATIC
  scatter.cpp
)
target_link_libraries(scatree_sampling PUBLIC scatree_volume scatree_io PRIVATE OpenVDB::openvdb TBB::tbb)
