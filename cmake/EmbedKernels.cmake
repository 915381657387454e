# EmbedKernels.cmake: turns every kernels/*.cl into a generated C++ table {name, source} compiled
# into the library, with a cmake -P script (no Python at build time).
file(GLOB SKIRT_KERNEL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.cl)
set(SKIRT_EMBED_OUT ${PROJECT_BINARY_DIR}/generated/kernels_embedded.cpp)
add_custom_command(
  OUTPUT ${SKIRT_EMBED_OUT}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SKIRT_EMBED_OUT} -DKERNEL_DIR=${PROJECT_SOURCE_DIR}/kernels
          -P ${PROJECT_SOURCE_DIR}/cmake/embed_kernels_script.cmake
  DEPENDS ${SKIRT_KERNEL_FILES} ${PROJECT_SOURCE_DIR}/cmake/embed_kernels_script.cmake
  COMMENT "Embedding OpenCL kernels"
  VERBATIM)
