# gantrycal_warnings(target): warnings on for the project's own code. Third-party headers come in
# as SYSTEM includes, so their warnings do not show.
function(gantrycal_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(${target} PRIVATE -Wshadow=local)
  elseif(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # PCL's point-type macros (PCL_ADD_POINT4D in marker_point.h) are anonymous structs in unions.
    target_compile_options(${target} PRIVATE -Wno-gnu-anonymous-struct -Wno-nested-anon-types)
  endif()
  if(GANTRYCAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
