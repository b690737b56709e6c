# ARM build of the NUCLEO-F767ZI firmware (included from firmware/CMakeLists.txt when
# cross-compiling with cmake/arm-none-eabi.cmake). Outputs in the build directory:
#   rfv_nucleo_f767zi.elf .bin .hex .map, size.txt (arm-none-eabi-size -A), *.su (-fstack-usage)
#   and *.ci call-graph files (-fcallgraph-info=su) for the worst-case stack analysis.
set(BOARD_DIR ${CMAKE_CURRENT_SOURCE_DIR}/boards/nucleo_f767zi)
set(FW rfv_nucleo_f767zi)

add_executable(${FW}.elf
  ${RFV_CORE_SOURCES}
  ${BOARD_DIR}/startup.cpp
  ${BOARD_DIR}/clock.cpp
  ${BOARD_DIR}/edge_timing.cpp
  ${BOARD_DIR}/fault_record.cpp
  ${BOARD_DIR}/main.cpp)
target_include_directories(${FW}.elf PRIVATE core/include ${RFV_PROTOCOL_DIR} ${BOARD_DIR})
target_compile_options(${FW}.elf PRIVATE ${RFV_WARNINGS}
  $<$<COMPILE_LANGUAGE:CXX>:${RFV_CXX_FLAGS} -fno-threadsafe-statics -fno-use-cxa-atexit>
  -O2 -fstack-usage -fcallgraph-info=su)
target_link_options(${FW}.elf PRIVATE
  -T${BOARD_DIR}/stm32f767zi.ld -Wl,--gc-sections -Wl,-Map=${CMAKE_BINARY_DIR}/${FW}.map
  -Wl,--print-memory-usage -nostartfiles)
set_target_properties(${FW}.elf PROPERTIES LINK_DEPENDS ${BOARD_DIR}/stm32f767zi.ld)

add_custom_command(TARGET ${FW}.elf POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary ${FW}.elf ${FW}.bin
  COMMAND ${CMAKE_OBJCOPY} -O ihex ${FW}.elf ${FW}.hex
  COMMAND ${CMAKE_SIZE} -A ${FW}.elf > size.txt
  COMMAND ${CMAKE_SIZE} ${FW}.elf
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
  COMMENT "bin, hex and size report of ${FW}.elf")
