# RFV firmware. Two builds of the same portable core (firmware/core, no hardware headers):
#   host:  cmake -S firmware -B build/host
#          -> librfv_core.a, librfv_core.so (C ABI, core_c_api.h), Catch2 unit tests under ctest
#   ARM:   cmake -S firmware -B build/arm -DCMAKE_TOOLCHAIN_FILE=firmware/cmake/arm-none-eabi.cmake
#          -> rfv_nucleo_f767zi.elf/.bin/.hex/.map, size report, -fstack-usage files
# -Wall -Wextra -Werror on both. C++17, no exceptions, no RTTI.
cmake_minimum_required(VERSION 3.20)
project(rfv_firmware C CXX ASM)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

set(RFV_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(RFV_PROTOCOL_DIR ${RFV_ROOT}/protocol/cpp)

set(RFV_WARNINGS -Wall -Wextra -Werror -Wshadow)
set(RFV_CXX_FLAGS -fno-exceptions -fno-rtti -ffunction-sections -fdata-sections)

# The portable core: the same list is used by the ARM build and platformio.ini (build_src_filter).
set(RFV_CORE_SOURCES
  core/src/allocation.cpp
  core/src/arming.cpp
  core/src/config.cpp
  core/src/control_loop.cpp
  core/src/control_model.cpp
  core/src/controller.cpp
  core/src/core.cpp
  core/src/encoder.cpp
  core/src/estimator.cpp
  core/src/link_batcher.cpp
  core/src/health.cpp
  core/src/vn100_config.cpp
  core/src/vn100_parser.cpp
  core/src/wheel_rate.cpp
  core/src/xbee_rx.cpp
  ${RFV_PROTOCOL_DIR}/rfv_frame.cpp
)

function(rfv_core_target name type)
  add_library(${name} ${type} ${RFV_CORE_SOURCES} boards/hosted/core_c_api.cpp boards/hosted/air_module.cpp)
  target_include_directories(${name} PUBLIC core/include ${RFV_PROTOCOL_DIR})
  target_compile_options(${name} PRIVATE ${RFV_WARNINGS} $<$<COMPILE_LANGUAGE:CXX>:${RFV_CXX_FLAGS}>)
endfunction()

if(CMAKE_CROSSCOMPILING)
  include(boards/nucleo_f767zi/board.cmake)
  include(boards/mps2_an500/board.cmake)
else()
  rfv_core_target(rfv_core_static STATIC)
  set_target_properties(rfv_core_static PROPERTIES POSITION_INDEPENDENT_CODE ON)
  add_library(rfv_core SHARED ${RFV_CORE_SOURCES} boards/hosted/core_c_api.cpp boards/hosted/air_module.cpp)
  target_include_directories(rfv_core PUBLIC core/include ${RFV_PROTOCOL_DIR})
  target_compile_options(rfv_core PRIVATE ${RFV_WARNINGS} $<$<COMPILE_LANGUAGE:CXX>:${RFV_CXX_FLAGS}>)
  set_target_properties(rfv_core PROPERTIES CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                        LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

  find_path(CATCH2_INCLUDE catch2/catch.hpp PATHS /usr/include)
  if(CATCH2_INCLUDE)
    enable_testing()
    add_executable(rfv_core_tests
      tests/test_main.cpp
      tests/test_estimator.cpp
      tests/test_encoder.cpp
      tests/test_wheel_rate.cpp
      tests/test_vn100.cpp
      tests/test_telemetry.cpp
      tests/test_core.cpp
      tests/test_xbee_rx.cpp
      tests/test_push_some.cpp
      tests/test_allocation.cpp
      tests/test_exact_double.cpp
      tests/test_counter16.cpp)
    target_link_libraries(rfv_core_tests PRIVATE rfv_core_static)
    # boards/nucleo_f767zi: its portable counter16.hpp is tested here
    target_include_directories(rfv_core_tests PRIVATE ${CATCH2_INCLUDE} tests boards/nucleo_f767zi)
    target_compile_options(rfv_core_tests PRIVATE ${RFV_WARNINGS})
    target_compile_definitions(rfv_core_tests PRIVATE RFV_VECTORS_DIR="${RFV_ROOT}/protocol/vectors")
    add_test(NAME rfv_core_tests COMMAND rfv_core_tests)
  endif()
endif()
