# tests/fuzz/: libFuzzer targets, one per input format (fuzz_<input>.cpp), and fuzz_seeds, which writes
# their seed corpora with skirt's own writers. Built only with SKIRT_BUILD_FUZZ (clang, ASan + UBSan);
# scripts/fuzz.sh builds and runs them.
file(GLOB SKIRT_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
list(REMOVE_ITEM SKIRT_FUZZ_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds.cpp)
set(SKIRT_FUZZ_TARGETS "")
foreach(src ${SKIRT_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE skirt_core)
  list(APPEND SKIRT_FUZZ_TARGETS ${name})
endforeach()
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE skirt_core)
add_custom_target(fuzz_all DEPENDS ${SKIRT_FUZZ_TARGETS} fuzz_seeds)
