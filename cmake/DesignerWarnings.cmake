# Warnings for our own targets only (third-party headers are included as SYSTEM).
function(designer_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion)
  if(DESIGNER_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# designer_module(NAME SOURCES ... DEPS ...): one static library per module.
function(designer_module name)
  cmake_parse_arguments(M "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(designer_${name} STATIC ${M_SOURCES})
  add_library(designer::${name} ALIAS designer_${name})
  target_include_directories(designer_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(designer_${name} PUBLIC ${M_PUBLIC_DEPS} PRIVATE ${M_PRIVATE_DEPS})
  designer_warnings(designer_${name})
endfunction()
