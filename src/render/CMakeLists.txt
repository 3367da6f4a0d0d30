# Leaves, images (OpenEXR, libpng), POV-Ray scenes and runs, the Embree preview.
add_library(scatree_render STATIC
  image.cpp
  leaves.cpp
  povray.cpp
  preview.cpp
)
target_link_libraries(scatree_render PUBLIC scatree_io scatree_skeleton PRIVATE OpenEXR::OpenEXR PNG::PNG embree TBB::tbb)
