# lib/: skirt_core (every internal room, static, hidden symbols) and libskirt (the C API only).
include(${PROJECT_SOURCE_DIR}/cmake/EmbedKernels.cmake)
# SKIRT_ROOMS (developer option) limits the build to some rooms, e.g. "runtime" while others are mid-edit.
set(SKIRT_ROOMS "runtime;io;nn;geometry;body;field;mesh;model;synth;render" CACHE STRING "lib/ rooms to build")
# mesh (Poisson reconstruction) is built whenever its rooms body and field are: the C API calls it.
if("body" IN_LIST SKIRT_ROOMS AND "field" IN_LIST SKIRT_ROOMS AND NOT "mesh" IN_LIST SKIRT_ROOMS)
  list(APPEND SKIRT_ROOMS mesh)
endif()
# base (errors, files, checksums, the clock, the portable RNG) is the ground floor every room stands on.
if(NOT "base" IN_LIST SKIRT_ROOMS)
  list(PREPEND SKIRT_ROOMS base)
endif()
set(SKIRT_CORE_SOURCES "")
foreach(room ${SKIRT_ROOMS})
  file(GLOB_RECURSE room_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${room}/*.cpp)
  list(APPEND SKIRT_CORE_SOURCES ${room_sources})
endforeach()
add_library(skirt_core STATIC ${SKIRT_CORE_SOURCES} ${SKIRT_EMBED_OUT})
target_include_directories(skirt_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${FLANN_INCLUDE_DIR})
target_compile_definitions(skirt_core PUBLIC CL_TARGET_OPENCL_VERSION=120
  SKIRT_VERSION_STRING_BUILD="${PROJECT_VERSION}" SKIRT_BUILDING_LIBRARY)
target_link_libraries(skirt_core PUBLIC OpenCL::OpenCL clblast Eigen3::Eigen ZLIB::ZLIB PNG::PNG
  nlohmann_json::nlohmann_json Threads::Threads ${LZ4_LIBRARY})
if(OpenMP_CXX_FOUND)
  target_link_libraries(skirt_core PUBLIC OpenMP::OpenMP_CXX)
endif()
target_compile_options(skirt_core PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-ignored-attributes)
if(SKIRT_BUILD_FUZZ)
  # Coverage for libFuzzer in the library; only the fuzz targets link the fuzzer's main (-fsanitize=fuzzer).
  target_compile_options(skirt_core PRIVATE -fsanitize=fuzzer-no-link)
endif()

file(GLOB SKIRT_CAPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/capi/*.cpp)
add_library(skirt SHARED ${SKIRT_CAPI_SOURCES})
target_link_libraries(skirt PRIVATE skirt_core)
target_include_directories(skirt PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/capi>
  $<INSTALL_INTERFACE:include>)
target_compile_definitions(skirt PRIVATE SKIRT_BUILDING_LIBRARY)
set_target_properties(skirt PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
# Template instantiations from libstdc++ headers carry default visibility; the version script hides them.
target_link_options(skirt PRIVATE -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/capi/exports.map)
set_target_properties(skirt PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/capi/exports.map)

# ---- Install and packaging: libskirt + the public headers, a CMake package (find_package(skirt) ->
# skirt::skirt) and a pkg-config file. skirt_core is linked privately into the shared library and is
# neither installed nor named in the exported targets (a PRIVATE dependency of a SHARED library).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
add_library(skirt::skirt ALIAS skirt)
set_target_properties(skirt PROPERTIES PUBLIC_HEADER "${CMAKE_CURRENT_SOURCE_DIR}/capi/skirt.h;${CMAKE_CURRENT_SOURCE_DIR}/capi/skirt.hpp")
install(TARGETS skirt EXPORT skirtTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  PUBLIC_HEADER DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(SKIRT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/skirt)
install(EXPORT skirtTargets NAMESPACE skirt:: DESTINATION ${SKIRT_CMAKE_DIR} FILE skirtTargets.cmake)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/skirtConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/skirtConfig.cmake INSTALL_DESTINATION ${SKIRT_CMAKE_DIR})
# 0.x: minor versions may break the API, so only the same minor version is compatible.
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/skirtConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/skirtConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/skirtConfigVersion.cmake
  DESTINATION ${SKIRT_CMAKE_DIR})
# The .pc file finds its prefix from its own folder, so `cmake --install --prefix <any>` works.
file(RELATIVE_PATH SKIRT_PC_TO_PREFIX /p/${CMAKE_INSTALL_LIBDIR}/pkgconfig /p)
configure_file(${PROJECT_SOURCE_DIR}/cmake/skirt.pc.in ${CMAKE_CURRENT_BINARY_DIR}/skirt.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/skirt.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
