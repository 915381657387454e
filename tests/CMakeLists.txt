# tests/: one GoogleTest executable per tests/test_*.cpp (one ctest entry each, so a process pays the
# kernel-compile start-up once), plus C tests that compile against the public C header only.
find_package(GTest REQUIRED)
file(GLOB SKIRT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
set(SKIRT_TEST_ENV "SKIRT_CACHE_DIR=${PROJECT_BINARY_DIR}/skirt-cache"
  "SKIRT_TEST_DATA=${CMAKE_CURRENT_SOURCE_DIR}/data")
# Tests that compare two training runs get a ctest entry of their own on a deterministic runtime: PoCL
# with one worker thread runs work-groups in index order, so float atomics sum the same way every run
# and a resume must match bit for bit (test::expect_resume_matches). Not slower on a 2-core machine.
set(SKIRT_EXACT_test_model_train "ModelTrain.ResumedEqualsUninterrupted")
set(SKIRT_EXACT_test_model_outfits "Outfits.ResumedMultiOutfitRunEqualsUninterrupted")
set(SKIRT_EXACT_test_model_killsafe "KillSafe.SigkillAnywhereThenResumeEqualsUninterrupted")
set(SKIRT_TEST_FILTER "" CACHE STRING "developer option: regex of test names to build (empty: all)")
foreach(src ${SKIRT_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  if(SKIRT_TEST_FILTER AND NOT name MATCHES "${SKIRT_TEST_FILTER}")
    continue()
  endif()
  if(name MATCHES "^test_capi")
    # C API tests link the shared library like a host application: public headers only.
    add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/support/raw_enums.c)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)  # helpers
    target_link_libraries(${name} PRIVATE skirt GTest::gtest GTest::gtest_main)
  else()
    add_executable(${name} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/support/test_support.cpp)
    target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support)
    target_compile_definitions(${name} PRIVATE SKIRT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_libraries(${name} PRIVATE skirt_core GTest::gtest GTest::gtest_main)
  endif()
  set(exact "${SKIRT_EXACT_${name}}")
  if(exact)
    add_test(NAME ${name} COMMAND ${name} --gtest_brief=1 --gtest_filter=-${exact})
    add_test(NAME ${name}_exact COMMAND ${name} --gtest_brief=1 --gtest_filter=${exact})
    set_tests_properties(${name}_exact PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV};POCL_MAX_PTHREAD_COUNT=1" TIMEOUT 900)
  else()
    add_test(NAME ${name} COMMAND ${name} --gtest_brief=1)
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 900)
endforeach()

# C tests: compiled as C99 against lib/capi/skirt.h and linked with the shared library only.
file(GLOB SKIRT_C_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ctest_*.c)
foreach(src ${SKIRT_C_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE skirt)
  if(SKIRT_SANITIZE)
    # libskirt's UBSan checks need the C++ sanitizer runtimes, which only a C++ link brings in.
    set_target_properties(${name} PROPERTIES LINKER_LANGUAGE CXX)
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 600)
endforeach()

# Only the C API is exported from libskirt (-fvisibility=hidden everywhere else).
add_test(NAME exported_symbols COMMAND ${CMAKE_COMMAND} -DLIB=$<TARGET_FILE:skirt> -DNM=${CMAKE_NM}
  -P ${PROJECT_SOURCE_DIR}/cmake/check_exports.cmake)

# Every room of lib/ includes only the rooms docs/architecture.md's floor table lets it stand on.
add_test(NAME include_floors COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_floors.cmake)

# The minimal embedding examples (examples/c, examples/cpp) run end to end on a tiny dataset and config.
if(TARGET skirt_minimal_c)
  foreach(lang c cpp)
    add_test(NAME example_minimal_${lang} COMMAND skirt_minimal_${lang} ${CMAKE_CURRENT_BINARY_DIR}/minimal-${lang}-data)
    set_tests_properties(example_minimal_${lang} PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 300
      PASS_REGULAR_EXPRESSION "points [1-9][0-9]*\nbbox min")
  endforeach()
endif()

# Install into a temporary prefix and build consumers of the package (find_package and pkg-config).
add_test(NAME package_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/run.sh ${PROJECT_BINARY_DIR}
  ${CMAKE_CURRENT_BINARY_DIR}/package-test ${CMAKE_C_COMPILER} ${CMAKE_CXX_COMPILER})
set_tests_properties(package_install PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 300
  PASS_REGULAR_EXPRESSION "package test passed")

# Python: a venv under the build folder (created once by the setup fixture), the package installed with
# pip, its pytest suite and the minimal Python example (bindings/python/run_tests.sh does the steps).
find_program(SKIRT_PYTHON3 python3)
if(SKIRT_PYTHON3)
  set(SKIRT_PY_RUN bash ${PROJECT_SOURCE_DIR}/bindings/python/run_tests.sh ${PROJECT_BINARY_DIR})
  add_test(NAME python_setup COMMAND ${SKIRT_PY_RUN} setup)
  add_test(NAME python_pytest COMMAND ${SKIRT_PY_RUN} pytest)
  add_test(NAME example_minimal_python COMMAND ${SKIRT_PY_RUN} example ${PROJECT_SOURCE_DIR}/examples/python/minimal.py
    ${CMAKE_CURRENT_BINARY_DIR}/minimal-python-data)
  set_tests_properties(python_setup PROPERTIES FIXTURES_SETUP skirt_python ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 600)
  set_tests_properties(python_pytest example_minimal_python PROPERTIES FIXTURES_REQUIRED skirt_python
    ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 600)
  # Many subjects on a local Ray cluster (ray from PyPI into the venv; the test starts and stops the cluster).
  add_test(NAME python_cluster COMMAND ${SKIRT_PY_RUN} cluster)
  set_tests_properties(python_cluster PROPERTIES FIXTURES_REQUIRED skirt_python ENVIRONMENT "${SKIRT_TEST_ENV}"
    TIMEOUT 900)
  set_tests_properties(example_minimal_python PROPERTIES PASS_REGULAR_EXPRESSION "points [1-9][0-9]*\nbbox min")
  # `import skirt` in a fresh venv against an installed prefix, SKIRT_LIBRARY unset (tests/package/python_import.sh).
  add_test(NAME python_import_installed COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/python_import.sh
    ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}/bindings/python)
  set_tests_properties(python_import_installed PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 600
    PASS_REGULAR_EXPRESSION "python import test passed")
endif()

# The misuse table checks that every function of skirt.h has rows.
if(TARGET test_capi_misuse_table)
  target_compile_definitions(test_capi_misuse_table PRIVATE SKIRT_HEADER="${PROJECT_SOURCE_DIR}/lib/capi/skirt.h")
endif()

# test_capi_avatar owns cl_mem buffers for skirt_avatar_animate_cl, as a host application would.
if(TARGET test_capi_avatar)
  target_link_libraries(test_capi_avatar PRIVATE OpenCL::OpenCL)
endif()

# The kill-safe training test runs the skirt command; without it, it is not built.
if(TARGET skirt_cli AND TARGET test_model_killsafe)
  target_compile_definitions(test_model_killsafe PRIVATE SKIRT_CLI="$<TARGET_FILE:skirt_cli>")
  add_dependencies(test_model_killsafe skirt_cli)
elseif(TARGET test_model_killsafe)
  set_target_properties(test_model_killsafe PROPERTIES EXCLUDE_FROM_ALL ON)
  set_tests_properties(test_model_killsafe PROPERTIES DISABLED ON)
endif()

# The CLI's report writers (examples/cli/report.cpp: host-only, no device) tested on their own.
if(TARGET test_cli_report)
  target_sources(test_cli_report PRIVATE ${PROJECT_SOURCE_DIR}/examples/cli/report.cpp)
  target_include_directories(test_cli_report PRIVATE ${PROJECT_SOURCE_DIR}/examples/cli)
endif()

# The command line: every subcommand on tiny inputs (tests/cli/test_cli.sh).
if(TARGET skirt_cli)
  add_test(NAME cli_subcommands COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.sh $<TARGET_FILE:skirt_cli>
    ${CMAKE_CURRENT_BINARY_DIR}/cli-scratch)
  set_tests_properties(cli_subcommands PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 1200)
  # Progress on a non-terminal: one estimate per line, few lines, eval's frames (tests/cli/test_cli_progress.sh).
  add_test(NAME cli_progress COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli_progress.sh $<TARGET_FILE:skirt_cli>
    ${CMAKE_CURRENT_BINARY_DIR}/cli-progress-scratch)
  set_tests_properties(cli_progress PROPERTIES ENVIRONMENT "${SKIRT_TEST_ENV}" TIMEOUT 900
    PASS_REGULAR_EXPRESSION "test_cli_progress: passed")
endif()
