# Shared by every folder: error types and checks, the HDF5 wrapper, atomic file output, version.
file(GLOB_RECURSE common_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(touchdown_common STATIC ${common_sources} ${TOUCHDOWN_GIT_SHA_SOURCE})
set_source_files_properties(${TOUCHDOWN_GIT_SHA_SOURCE} PROPERTIES GENERATED TRUE)
add_dependencies(touchdown_common touchdown_git_sha)
target_include_directories(touchdown_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  ${CMAKE_BINARY_DIR}/generated ${HDF5_INCLUDE_DIRS})
target_link_libraries(touchdown_common PUBLIC ${HDF5_HL_LIBRARIES} ${HDF5_C_LIBRARIES} PRIVATE touchdown_options)
target_compile_definitions(touchdown_common PUBLIC ${HDF5_DEFINITIONS})
