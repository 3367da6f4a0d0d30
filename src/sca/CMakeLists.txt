# The growth engine (space colonization) and the rule primitives it shares with its reference.
add_library(scatree_sca STATIC
  growth.cpp
  rules.cpp
)
target_link_libraries(scatree_sca PUBLIC scatree_core scatree_io scatree_skeleton PRIVATE TBB::tbb)
