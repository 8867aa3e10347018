# gantrycal_warnings(target): warnings on for the project's own code. Third-party headers come in
# as SYSTEM includes, so their warnings do not show.
function(gantrycal_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow=local)
  if(GANTRYCAL_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
