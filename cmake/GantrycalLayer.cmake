# gantrycal_add_layer(NAME): the library gantrycal_NAME of NAME/src/**/*.cpp, its public headers in
# NAME/include, exported and aliased as gantrycal::NAME, with the project's warnings. Each layer's
# CMakeLists.txt adds its own dependencies.
function(gantrycal_add_layer name)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  add_library(gantrycal_${name} ${sources})
  add_library(gantrycal::${name} ALIAS gantrycal_${name})
  set_target_properties(gantrycal_${name} PROPERTIES EXPORT_NAME ${name} OUTPUT_NAME gantrycal_${name})
  target_include_directories(gantrycal_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:include>)
  gantrycal_warnings(gantrycal_${name})
endfunction()
