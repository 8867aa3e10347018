# gantrycal_embed_stylesheet(TARGET CSS SYMBOL): TARGET gets a source, generated in the build tree
# whenever CSS (or the generator) changes, that defines `extern const char SYMBOL[]` (SYMBOL
# qualified by its namespace, e.g. gantrycal::pipeline::kReportCss) holding the stylesheet as one
# line (cmake/embed_stylesheet.cmake says what is dropped). So the stylesheet is kept and
# reviewed as CSS, and a page that must open offline still carries it inline; nothing is
# downloaded.
set(_gantrycal_embed_stylesheet_script ${CMAKE_CURRENT_LIST_DIR}/embed_stylesheet.cmake)

function(gantrycal_embed_stylesheet target css symbol)
  get_filename_component(name ${css} NAME)
  set(output ${CMAKE_CURRENT_BINARY_DIR}/embedded/${name}.cpp)
  add_custom_command(
    OUTPUT ${output}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${css} -DOUTPUT=${output} -DSYMBOL=${symbol}
            -P ${_gantrycal_embed_stylesheet_script}
    DEPENDS ${css} ${_gantrycal_embed_stylesheet_script}
    COMMENT "Embedding ${name}"
    VERBATIM)
  target_sources(${target} PRIVATE ${output})
endfunction()
