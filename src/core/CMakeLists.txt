add_library(scatree_core STATIC
  atomic_file.cpp
  error.cpp
  hash.cpp
  interrupt.cpp
  log.cpp
  math.cpp
  random.cpp
  regular_file.cpp
  text.cpp
)
target_include_directories(scatree_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(scatree_core PUBLIC Imath::Imath PRIVATE xxhash::xxhash)
